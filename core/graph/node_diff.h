// DiffNodePoses: which nodes moved between two estimates of one map (two
// versions, or the head before and after a rollback), and by how much.
//
// Nodes are matched by id. Pure; O(n log k) for the k moves listed.
#ifndef LOOPMAP_CORE_GRAPH_NODE_DIFF_H_
#define LOOPMAP_CORE_GRAPH_NODE_DIFF_H_

#include <cstdint>
#include <span>
#include <vector>

#include "core/graph/pose_graph.h"

namespace loopmap {

struct NodeMove {
  NodeId node;
  Pose2 from;
  Pose2 to;
  double moved_m = 0.0;
  double turned_rad = 0.0;  // |wrapped heading change|
};

struct NodeDiff {
  int64_t compared = 0;  // Nodes in both.
  int64_t moved = 0;     // Of those, moved by at least min_move_m (or turned by min_move_m rad).
  int64_t added = 0;     // Only in `to`.
  int64_t removed = 0;   // Only in `from`.
  double max_moved_m = 0.0;
  double mean_moved_m = 0.0;    // Over the moved nodes.
  std::vector<NodeMove> moves;  // The largest max_listed_moves moves, largest first.
};

struct NodeDiffOptions {
  // A node moved when its position changed by at least this many metres or
  // its heading by this many radians.
  double min_move_m = 1e-3;
  // How many of the largest moves NodeDiff::moves lists; the counts and the
  // statistics cover every moved node.
  int max_listed_moves = 1000;
};

NodeDiff DiffNodePoses(std::span<const GraphNode> from, std::span<const GraphNode> to,
                       const NodeDiffOptions& options);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_GRAPH_NODE_DIFF_H_
