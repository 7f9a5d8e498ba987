#include "client/graph_io/graph_file_keyframes.h"

#include <Eigen/Dense>
#include <utility>

#include "absl/strings/str_format.h"

namespace loopmap {
namespace {

absl::StatusOr<Eigen::Matrix3d> Covariance(const Se2Edge& edge, int64_t from_id, int64_t to_id) {
  Eigen::FullPivLU<Eigen::Matrix3d> lu(edge.information);
  if (!lu.isInvertible()) {
    return absl::InvalidArgumentError(
        absl::StrFormat("edge %d -> %d: information matrix is singular", from_id, to_id));
  }
  return lu.inverse();
}

std::array<double, 9> RowMajor(const Eigen::Matrix3d& m) {
  std::array<double, 9> out;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out[static_cast<size_t>(3 * r + c)] = m(r, c);
  }
  return out;
}

// The adjoint of T in SE(2), for perturbations on the right: a tangent vector
// at T^-1's tip maps to one at T's by -Ad(T) (the sign drops out of A S A^T).
Eigen::Matrix3d Adjoint(const Pose2& T) {
  Eigen::Matrix3d ad;
  const double c = std::cos(T.theta), s = std::sin(T.theta);
  ad << c, -s, T.y, s, c, -T.x, 0, 0, 1;
  return ad;
}

}  // namespace

absl::StatusOr<std::vector<GraphFileKeyframe>> GraphFileKeyframes(const Se2GraphFile& graph) {
  const size_t n = graph.problem.poses.size();
  std::vector<GraphFileKeyframe> keyframes(n);
  std::vector<bool> chained(n, false);
  auto id = [&](NodeId node) { return graph.file_ids[static_cast<size_t>(node.value())]; };
  for (const Se2Edge& edge : graph.problem.edges) {
    const auto from = static_cast<size_t>(edge.from.value());
    const auto to = static_cast<size_t>(edge.to.value());
    absl::StatusOr<Eigen::Matrix3d> covariance = Covariance(edge, id(edge.from), id(edge.to));
    if (!covariance.ok()) return covariance.status();
    if (to == from + 1 && !chained[to]) {
      // A keyframe carries one odometry step: the file's first edge into the
      // node. A second odometry edge between the same two nodes is dropped
      // (intel, M3500, city10000 and manhattan have none); proposing it as a loop to the
      // previous keyframe would be the way to keep it.
      chained[to] = true;
      keyframes[to].odometry_covariance = RowMajor(*covariance);
      keyframes[to].T_odom_robot = edge.T_from_to;  // Composed below, in order.
      continue;
    }
    if (to == from + 1) continue;
    GraphFileLoop loop;
    if (from < to) {
      loop.matched = from;
      loop.T_matched_query = edge.T_from_to;
      loop.covariance = RowMajor(*covariance);
      keyframes[to].loops.push_back(loop);
    } else {
      loop.matched = to;
      loop.T_matched_query = Inverse(edge.T_from_to);
      const Eigen::Matrix3d ad = Adjoint(edge.T_from_to);
      loop.covariance = RowMajor(ad * *covariance * ad.transpose());
      keyframes[from].loops.push_back(loop);
    }
  }
  for (size_t k = 1; k < n; ++k) {
    if (!chained[k]) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "node %d has no odometry edge from node %d: import streams one robot's chain of "
          "consecutive ids",
          graph.file_ids[k], graph.file_ids[k - 1]));
    }
    keyframes[k].T_odom_robot = Compose(keyframes[k - 1].T_odom_robot, keyframes[k].T_odom_robot);
  }
  return keyframes;
}

}  // namespace loopmap
