#include "core/graph/optimizer/loop_consistency_gate.h"

#include <cstdlib>
#include <unordered_map>

#include "Eigen/Cholesky"
#include "Eigen/LU"

namespace loopmap {
namespace {

bool IsOdometry(const Se2Edge& e) {
  return e.kind == EdgeKind::kOdometry && e.to.value() == e.from.value() + 1;
}

// A loop oriented so that a <= b, with its measurement T_a_b.
struct Loop {
  int edge;
  int a, b;
  Pose2 T_a_b;
  Eigen::Matrix3d covariance;
};

}  // namespace

absl::Status LoopGateOptions::Validate() const {
  if (window < 1) return absl::InvalidArgumentError("LoopGateOptions.window must be >= 1");
  if (!(gamma > 0)) return absl::InvalidArgumentError("LoopGateOptions.gamma must be > 0");
  if (min_consistent_partners < 0) {
    return absl::InvalidArgumentError("LoopGateOptions.min_consistent_partners must be >= 0");
  }
  return absl::OkStatus();
}

absl::StatusOr<LoopGateResult> GateLoopClosures(const Se2Problem& problem,
                                                const LoopGateOptions& options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  if (absl::Status s = problem.Validate(); !s.ok()) return s;
  const int n = problem.num_nodes();
  // Dead reckoning along the chain; segment ids break it where odometry is missing.
  std::vector<Pose2> T_world_odo(n);
  std::vector<Eigen::Matrix3d> step_cov(n, Eigen::Matrix3d::Zero());  // Of the step k-1 -> k.
  std::vector<int> segment(n, 0);
  std::vector<const Se2Edge*> step(n, nullptr);
  for (const Se2Edge& e : problem.edges) {
    if (IsOdometry(e) && step[e.to.value()] == nullptr) step[e.to.value()] = &e;
  }
  std::vector<Eigen::Matrix3d> cum_cov(n, Eigen::Matrix3d::Zero());
  for (int k = 1; k < n; ++k) {
    if (step[k] == nullptr) {
      segment[k] = segment[k - 1] + 1;
      continue;
    }
    segment[k] = segment[k - 1];
    T_world_odo[k] = Compose(T_world_odo[k - 1], step[k]->T_from_to);
    cum_cov[k] = cum_cov[k - 1] + step[k]->information.inverse();
  }
  auto leg = [&](int from, int to) { return Between(T_world_odo[from], T_world_odo[to]); };
  auto leg_cov = [&](int x, int y) {
    return x < y ? Eigen::Matrix3d(cum_cov[y] - cum_cov[x])
                 : Eigen::Matrix3d(cum_cov[x] - cum_cov[y]);
  };

  std::vector<Loop> loops;
  LoopGateResult result;
  result.keep.assign(problem.edges.size(), true);
  result.partners.assign(problem.edges.size(), 0);
  for (size_t k = 0; k < problem.edges.size(); ++k) {
    const Se2Edge& e = problem.edges[k];
    if (IsOdometry(e)) continue;
    const int i = static_cast<int>(e.from.value()), j = static_cast<int>(e.to.value());
    const Eigen::Matrix3d cov = e.information.inverse();
    loops.push_back(i <= j ? Loop{static_cast<int>(k), i, j, e.T_from_to, cov}
                           : Loop{static_cast<int>(k), j, i, Inverse(e.T_from_to), cov});
  }
  result.loops = static_cast<int>(loops.size());
  std::unordered_map<int, std::vector<int>> buckets;  // a / window -> loop indices.
  for (size_t k = 0; k < loops.size(); ++k) buckets[loops[k].a / options.window].push_back(k);

  for (size_t p = 0; p < loops.size(); ++p) {
    const Loop& x = loops[p];
    const int bucket = x.a / options.window;
    for (int bb = bucket - 1; bb <= bucket + 1; ++bb) {
      auto it = buckets.find(bb);
      if (it == buckets.end()) continue;
      for (int q : it->second) {
        if (q <= static_cast<int>(p)) continue;  // Each pair once.
        const Loop& y = loops[q];
        if (std::abs(x.a - y.a) > options.window || std::abs(x.b - y.b) > options.window) continue;
        if (segment[x.a] != segment[y.a] || segment[x.b] != segment[y.b]) continue;
        // Cycle x.a -> x.b (Z_x), x.b -> y.b (odometry), y.b -> y.a (Z_y^-1),
        // y.a -> x.a (odometry): compare Z_x with O(x.a, y.a) Z_y O(y.b, x.b).
        const Pose2 predicted = Compose(Compose(leg(x.a, y.a), y.T_a_b), leg(y.b, x.b));
        const Pose2 err = Between(x.T_a_b, predicted);
        const Eigen::Vector3d e(err.x, err.y, WrapAngle(err.theta));
        const Eigen::Matrix3d cov =
            x.covariance + y.covariance + leg_cov(x.a, y.a) + leg_cov(x.b, y.b);
        const double d2 = e.dot(cov.ldlt().solve(e));
        if (d2 < options.gamma) {
          ++result.partners[x.edge];
          ++result.partners[y.edge];
        }
      }
    }
  }
  for (const Loop& x : loops) {
    if (result.partners[x.edge] < options.min_consistent_partners) {
      result.keep[x.edge] = false;
      ++result.rejected;
    }
  }
  return result;
}

Se2Problem KeepGatedEdges(const Se2Problem& problem, const LoopGateResult& gate) {
  Se2Problem out;
  out.poses = problem.poses;
  out.fixed = problem.fixed;
  for (size_t k = 0; k < problem.edges.size(); ++k) {
    if (gate.keep[k]) out.edges.push_back(problem.edges[k]);
  }
  return out;
}

}  // namespace loopmap
