// Se3Problem: a 3-D pose-graph least-squares problem in g2o's EDGE_SE3:QUAT
// convention.
//
// A pose T_world_i is (t_world_i, q_world_i) with a unit quaternion. For an
// edge measuring Z = T_i_j the error is
//     D = Z^-1 * T_world_i^-1 * T_world_j
//     e = [ t_D ; vec(q_D) ]        with q_D normalised to w >= 0,
// i.e. translation R_z^T (R_i^T (t_j - t_i) - t_z) and the quaternion's vector
// part (g2o's toVectorMQT), and chi2 = sum e^T Omega e with the 6x6
// information Omega ordered (x, y, z, qx, qy, qz). Ceres' pose_graph_3d
// example uses neither R_z^T nor the w >= 0 normalisation, and doubles the
// rotation part, so its cost differs by a constant factor on the rotation
// block and by the frame wherever Omega is anisotropic.
//
// Node ids are dense (node k is poses[k]); node 0 is the gauge unless `fixed`
// names others. A value type with no thread-safety of its own.
#ifndef LOOPMAP_CORE_GRAPH_OPTIMIZER_SE3_PROBLEM_H_
#define LOOPMAP_CORE_GRAPH_OPTIMIZER_SE3_PROBLEM_H_

#include <vector>

#include "Eigen/Core"
#include "Eigen/Geometry"
#include "absl/status/status.h"
#include "base/strong_id.h"
#include "core/graph/pose_graph.h"

namespace loopmap {

struct Pose3 {
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
};

inline Pose3 Compose(const Pose3& T_a_b, const Pose3& T_b_c) {
  return {T_a_b.t + T_a_b.q * T_b_c.t, (T_a_b.q * T_b_c.q).normalized()};
}
inline Pose3 Inverse(const Pose3& T_a_b) {
  const Eigen::Quaterniond q_b_a = T_a_b.q.conjugate();
  return {-(q_b_a * T_a_b.t), q_b_a};
}

struct Se3Edge {
  NodeId from;
  NodeId to;
  EdgeKind kind = EdgeKind::kOdometry;
  Pose3 T_from_to;
  Eigen::Matrix<double, 6, 6> information = Eigen::Matrix<double, 6, 6>::Identity();
};

struct Se3Problem {
  std::vector<Pose3> poses;
  std::vector<Se3Edge> edges;
  std::vector<NodeId> fixed;  // Empty means node 0.

  int num_nodes() const { return static_cast<int>(poses.size()); }
  // As Se2Problem::Validate: node ids in range, finite, unit-normable
  // quaternions, symmetric positive-definite information.
  absl::Status Validate() const;
};

Eigen::Matrix<double, 6, 1> Se3EdgeError(const Se3Edge& edge, const Pose3& T_world_from,
                                         const Pose3& T_world_to);
double Se3Chi2(const Se3Problem& problem, const std::vector<Pose3>& poses);

// Breadth-first spanning-tree initial guess over all edges from node 0 (or the
// first fixed node); `odometry_first` chains to == from + 1 edges first, as for
// files without vertices. Unreached nodes keep their pose.
std::vector<Pose3> InitialSe3Poses(const Se3Problem& problem, bool odometry_first);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_GRAPH_OPTIMIZER_SE3_PROBLEM_H_
