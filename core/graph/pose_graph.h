// PoseGraph: the nodes and edges of one map at one version, as plain values.
//
// Node ids are dense and assigned in insertion order (node i is nodes[i]), which
// keeps neighbour lookups O(1) and lets relaxation sweep in creation order.
// A PoseGraph is a value: copy it to edit it; it has no thread-safety of its own.
#ifndef LOOPMAP_CORE_GRAPH_POSE_GRAPH_H_
#define LOOPMAP_CORE_GRAPH_POSE_GRAPH_H_

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "base/strong_id.h"
#include "core/types.h"

namespace loopmap {

struct GraphNode {
  NodeId id;
  Pose2 T_world_node;  // Current estimate.
  // Positional uncertainty, in metres (the paper's "variance", treated as a
  // radius so it can be compared against a Euclidean distance, see DESIGN.md §5).
  double variance = 0.0;
};

enum class EdgeKind { kOdometry = 1, kLoop = 2 };

struct GraphEdge {
  NodeId from;
  NodeId to;
  EdgeKind kind = EdgeKind::kOdometry;
  Pose2 T_from_to;  // Measured pose of `to` in `from`'s frame.
  // Uncertainty of the measurement's translation, metres (Duckett's v_d).
  double variance = 0.0;
  // Uncertainty of the measurement's rotation, radians (1-sigma).
  double theta_sigma = 0.05;
  // The measurement's full information matrix in its own frame, when its
  // source stated one (a robot's odometry or loop covariance, an imported
  // file), as g2o's upper triangle (xx, xy, xt, yy, yt, tt). The optimiser
  // uses it in place of diag(1/v^2, 1/v^2, 1/theta_sigma^2); `variance` and
  // `theta_sigma` still summarise it for relaxation and path variances.
  // Absent: the sigmas are the information (edge_information.h).
  std::optional<std::array<double, 6>> information;
};

struct PoseGraph {
  std::vector<GraphNode> nodes;  // nodes[i].id == NodeId(i)
  std::vector<GraphEdge> edges;
};

}  // namespace loopmap

#endif  // LOOPMAP_CORE_GRAPH_POSE_GRAPH_H_
