#include "core/graph/path_variance.h"

#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <utility>
#include <vector>

namespace loopmap {

void AssignPathVariances(PoseGraph& graph) {
  const size_t n = graph.nodes.size();
  std::vector<std::vector<std::pair<size_t, double>>> adjacency(n);
  std::vector<bool> has_odometry_parent(n, false);
  for (const GraphEdge& edge : graph.edges) {
    const auto from = static_cast<size_t>(edge.from.value());
    const auto to = static_cast<size_t>(edge.to.value());
    if (from >= n || to >= n || !(edge.variance >= 0)) continue;
    adjacency[from].push_back({to, edge.variance});
    adjacency[to].push_back({from, edge.variance});
    if (edge.kind == EdgeKind::kOdometry) has_odometry_parent[to] = true;
  }
  std::vector<double> best(n, std::numeric_limits<double>::infinity());
  using Entry = std::pair<double, size_t>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> queue;
  for (size_t i = 0; i < n; ++i) {
    if (!has_odometry_parent[i]) {
      best[i] = 0.0;
      queue.push({0.0, i});
    }
  }
  while (!queue.empty()) {
    const auto [distance, node] = queue.top();
    queue.pop();
    if (distance > best[node]) continue;
    for (const auto& [next, variance] : adjacency[node]) {
      if (distance + variance < best[next]) {
        best[next] = distance + variance;
        queue.push({best[next], next});
      }
    }
  }
  for (size_t i = 0; i < n; ++i) {
    if (std::isfinite(best[i])) graph.nodes[i].variance = best[i];
  }
}

}  // namespace loopmap
