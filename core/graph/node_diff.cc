#include "core/graph/node_diff.h"

#include <algorithm>
#include <cmath>

#include "absl/container/flat_hash_map.h"

namespace loopmap {

NodeDiff DiffNodePoses(std::span<const GraphNode> from, std::span<const GraphNode> to,
                       const NodeDiffOptions& options) {
  const double min_move_m = options.min_move_m;
  absl::flat_hash_map<int64_t, const GraphNode*> before;
  before.reserve(from.size());
  for (const GraphNode& node : from) before[node.id.value()] = &node;
  NodeDiff diff;
  double sum = 0.0;
  for (const GraphNode& node : to) {
    auto it = before.find(node.id.value());
    if (it == before.end()) {
      ++diff.added;
      continue;
    }
    ++diff.compared;
    const Pose2& a = it->second->T_world_node;
    const Pose2& b = node.T_world_node;
    const double moved = Distance(a, b);
    const double turned = std::abs(WrapAngle(b.theta - a.theta));
    if (moved < min_move_m && turned < min_move_m) continue;
    ++diff.moved;
    sum += moved;
    diff.max_moved_m = std::max(diff.max_moved_m, moved);
    diff.moves.push_back({node.id, a, b, moved, turned});
  }
  diff.removed = static_cast<int64_t>(from.size()) - diff.compared;
  if (diff.moved > 0) diff.mean_moved_m = sum / static_cast<double>(diff.moved);
  const size_t listed =
      std::min(diff.moves.size(), static_cast<size_t>(std::max(options.max_listed_moves, 0)));
  std::partial_sort(diff.moves.begin(), diff.moves.begin() + static_cast<std::ptrdiff_t>(listed),
                    diff.moves.end(), [](const NodeMove& x, const NodeMove& y) {
                      return x.moved_m != y.moved_m ? x.moved_m > y.moved_m : x.node < y.node;
                    });
  diff.moves.resize(listed);
  return diff;
}

}  // namespace loopmap
