#include "core/graph/optimizer/se3_problem.h"

#include <cmath>
#include <deque>

#include "Eigen/Cholesky"
#include "absl/strings/str_format.h"

namespace loopmap {

absl::Status Se3Problem::Validate() const {
  const int64_t n = num_nodes();
  for (int64_t k = 0; k < n; ++k) {
    if (!poses[k].t.allFinite() || !poses[k].q.coeffs().allFinite() || poses[k].q.norm() < 1e-9) {
      return absl::InvalidArgumentError(absl::StrFormat("node %d has an invalid pose", k));
    }
  }
  for (size_t k = 0; k < edges.size(); ++k) {
    const Se3Edge& e = edges[k];
    if (e.from.value() < 0 || e.from.value() >= n || e.to.value() < 0 || e.to.value() >= n ||
        e.from == e.to) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "edge %d (%d -> %d) names a node outside [0, %d) or joins a node to itself", k,
          e.from.value(), e.to.value(), n));
    }
    if (!e.T_from_to.t.allFinite() || !e.T_from_to.q.coeffs().allFinite() ||
        e.T_from_to.q.norm() < 1e-9 || !e.information.allFinite()) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "edge %d (%d -> %d) has an invalid measurement", k, e.from.value(), e.to.value()));
    }
    if ((e.information - e.information.transpose()).cwiseAbs().maxCoeff() >
            1e-9 * std::max(1.0, e.information.cwiseAbs().maxCoeff()) ||
        e.information.llt().info() != Eigen::Success) {
      return absl::InvalidArgumentError(
          absl::StrFormat("edge %d (%d -> %d) has an information matrix that is not symmetric "
                          "positive definite",
                          k, e.from.value(), e.to.value()));
    }
  }
  for (NodeId id : fixed) {
    if (id.value() < 0 || id.value() >= n) {
      return absl::InvalidArgumentError(
          absl::StrFormat("fixed node %d is out of range", id.value()));
    }
  }
  return absl::OkStatus();
}

Eigen::Matrix<double, 6, 1> Se3EdgeError(const Se3Edge& edge, const Pose3& T_world_from,
                                         const Pose3& T_world_to) {
  const Pose3 D = Compose(Inverse(edge.T_from_to), Compose(Inverse(T_world_from), T_world_to));
  Eigen::Quaterniond q = D.q.normalized();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  Eigen::Matrix<double, 6, 1> e;
  e << D.t, q.vec();
  return e;
}

double Se3Chi2(const Se3Problem& problem, const std::vector<Pose3>& poses) {
  double chi2 = 0;
  for (const Se3Edge& edge : problem.edges) {
    const Eigen::Matrix<double, 6, 1> e =
        Se3EdgeError(edge, poses[edge.from.value()], poses[edge.to.value()]);
    chi2 += e.dot(edge.information * e);
  }
  return chi2;
}

std::vector<Pose3> InitialSe3Poses(const Se3Problem& problem, bool odometry_first) {
  std::vector<Pose3> poses = problem.poses;
  if (poses.empty()) return poses;
  const int root = problem.fixed.empty() ? 0 : static_cast<int>(problem.fixed.front().value());
  std::vector<bool> placed(poses.size(), false);
  placed[root] = true;
  struct Incidence {
    int edge;
    bool forward;
  };
  for (int pass = odometry_first ? 0 : 1; pass < 2; ++pass) {
    std::vector<std::vector<Incidence>> adjacency(poses.size());
    for (size_t k = 0; k < problem.edges.size(); ++k) {
      const Se3Edge& e = problem.edges[k];
      if (pass == 0 && e.to.value() != e.from.value() + 1) continue;
      adjacency[e.from.value()].push_back({static_cast<int>(k), true});
      adjacency[e.to.value()].push_back({static_cast<int>(k), false});
    }
    std::deque<int> queue;
    for (size_t k = 0; k < placed.size(); ++k) {
      if (placed[k]) queue.push_back(static_cast<int>(k));
    }
    while (!queue.empty()) {
      const int node = queue.front();
      queue.pop_front();
      for (const Incidence& inc : adjacency[node]) {
        const Se3Edge& e = problem.edges[inc.edge];
        const int other = static_cast<int>(inc.forward ? e.to.value() : e.from.value());
        if (placed[other]) continue;
        poses[other] = Compose(poses[node], inc.forward ? e.T_from_to : Inverse(e.T_from_to));
        placed[other] = true;
        queue.push_back(other);
      }
    }
  }
  return poses;
}

}  // namespace loopmap
