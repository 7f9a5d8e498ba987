// Se2Problem: a 2-D pose-graph least-squares problem as the optimiser sees it,
// in g2o's EDGE_SE2 convention (ALGORITHMS.md §7).
//
// Each edge measures T_from_to with a full 3x3 information matrix Omega that
// acts in the MEASUREMENT frame, exactly as g2o files mean it. For poses
// T_world_i, T_world_j and measurement Z = T_from_to the error is
//     e = t2v(Z^-1 * T_world_i^-1 * T_world_j)
//       = [ R_z^T (R_i^T (t_j - t_i) - t_z) ;  wrap(th_j - th_i - th_z) ]
// and the problem minimises chi2 = sum_edges e^T Omega e. Ceres' pose_graph_2d
// example omits R_z^T and so minimises a different function wherever Omega's xy
// block is anisotropic or coupled to theta.
//
// Node ids are dense: node k is poses[k] and NodeId(k). Node 0 is the gauge
// anchor unless `fixed` says otherwise. A Se2Problem is a value with no
// thread-safety of its own; const access from several threads is safe.
#ifndef LOOPMAP_CORE_GRAPH_OPTIMIZER_SE2_PROBLEM_H_
#define LOOPMAP_CORE_GRAPH_OPTIMIZER_SE2_PROBLEM_H_

#include <vector>

#include "Eigen/Core"
#include "absl/status/status.h"
#include "base/strong_id.h"
#include "core/graph/pose_graph.h"
#include "core/types.h"

namespace loopmap {

struct Se2Edge {
  NodeId from;
  NodeId to;
  EdgeKind kind = EdgeKind::kOdometry;
  Pose2 T_from_to;  // Measured pose of `to` in `from`'s frame (g2o's Z).
  // Information of the error e above, in the measurement frame. Symmetric
  // positive definite; the order is (x, y, theta).
  Eigen::Matrix3d information = Eigen::Matrix3d::Identity();
};

struct Se2Problem {
  std::vector<Pose2> poses;  // Initial (or current) T_world_node, dense ids.
  std::vector<Se2Edge> edges;
  // Nodes held constant. Empty means "node 0", the default gauge.
  std::vector<NodeId> fixed;

  int num_nodes() const { return static_cast<int>(poses.size()); }

  // OK when every edge names existing, distinct nodes, every number is finite
  // and every information matrix is symmetric positive definite. Messages name
  // the edge index and its node ids.
  absl::Status Validate() const;
};

// g2o's error of one edge at the given poses (unwhitened).
Eigen::Vector3d Se2EdgeError(const Se2Edge& edge, const Pose2& T_world_from,
                             const Pose2& T_world_to);

// sum e^T Omega e over all edges at `poses` (g2o's chi2). CHECK-fails (a
// programmer bug) if poses.size() does not cover every edge's nodes.
double Se2Chi2(const Se2Problem& problem, const std::vector<Pose2>& poses);

// e^T Omega e of one edge.
double Se2EdgeChi2(const Se2Edge& edge, const std::vector<Pose2>& poses);

// Root mean square of the position differences of two equally long pose
// lists (trajectory error against a reference solution); 0 when empty.
double PositionRmse(const std::vector<Pose2>& a, const std::vector<Pose2>& b);

// One engine edge as an optimiser edge, with the information below.
Se2Edge Se2EdgeFromGraphEdge(const GraphEdge& edge, double min_sigma = 1e-6);

// The engine's graph as an optimiser problem. Information per edge is the
// stated one, else diag(1/v^2, 1/v^2, 1/theta_sigma^2) with v = edge.variance
// (a metre radius, see pose_graph.h), floored at `min_sigma` so a zero
// variance stays finite (EdgeInformation, edge_information.h).
// Poses start at the nodes' current estimates; node 0 is fixed.
Se2Problem Se2ProblemFromPoseGraph(const PoseGraph& graph, double min_sigma = 1e-6);

// Writes `poses` back into the engine graph's node estimates (headings wrapped).
// INVALID_ARGUMENT if the sizes differ.
absl::Status ApplyPosesToPoseGraph(const std::vector<Pose2>& poses, PoseGraph& graph);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_GRAPH_OPTIMIZER_SE2_PROBLEM_H_
