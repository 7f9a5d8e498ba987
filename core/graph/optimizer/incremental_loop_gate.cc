#include "core/graph/optimizer/incremental_loop_gate.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <queue>
#include <utility>

#include "Eigen/Core"
#include "Eigen/LU"
#include "absl/strings/str_format.h"
#include "ceres/ceres.h"
#include "core/graph/optimizer/robust_se2_solver.h"
#include "core/graph/optimizer/se2_edge_cost.h"

namespace loopmap {
namespace {

// Adjoint of T in SE(2), perturbations ordered (x, y, theta):
// T Exp(xi) T^-1 = Exp(Ad(T) xi).
Eigen::Matrix3d Adjoint(const Pose2& T) {
  const double c = std::cos(T.theta), s = std::sin(T.theta);
  Eigen::Matrix3d ad;
  ad << c, -s, T.y,  //
      s, c, -T.x,    //
      0.0, 0.0, 1.0;
  return ad;
}

// The walk's mutable state: estimate, adjacency of the accepted graph, the
// incrementally grown Ceres problem.
class Walk {
 public:
  Walk(const Se2Problem& problem, const IncrementalLoopGateOptions& options)
      : problem_(problem), options_(options) {
    const int n = problem.num_nodes();
    odometry_into_.assign(n, -1);
    covariance_.resize(problem.edges.size());
    for (size_t k = 0; k < problem.edges.size(); ++k) {
      const Se2Edge& edge = problem.edges[k];
      covariance_[k] = edge.information.inverse();
      if (IsOdometryEdge(edge) && odometry_into_[edge.to.value()] < 0) {
        odometry_into_[edge.to.value()] = static_cast<int>(k);
      }
    }
    adjacency_.resize(n);
    estimate_.resize(n);
    estimate_[0] = problem.poses[0];
    ChainFrom(0);
    parameters_.resize(n);
    ceres::Problem::Options problem_options;
    problem_options.enable_fast_removal = true;
    ceres_problem_ = std::make_unique<ceres::Problem>(problem_options);
    search_cov_.resize(n);
    search_dist_.assign(n, 0.0);
    search_epoch_.assign(n, 0);
    search_done_.assign(n, 0);
  }

  const std::vector<Pose2>& estimate() const { return estimate_; }
  int resolves() const { return resolves_; }
  double variance_factor() const { return variance_factor_; }

  // Covariance of X_f^-1 X_t (right perturbation in t's frame) along the
  // least-uncertain path over odometry and accepted loops among nodes <= newest.
  Eigen::Matrix3d PathCovariance(int f, int t, int newest) {
    ++epoch_;
    using Item = std::pair<double, int>;
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
    search_epoch_[f] = epoch_;
    search_done_[f] = 0;
    search_cov_[f].setZero();
    search_dist_[f] = 0.0;
    queue.push({0.0, f});
    int pops = 0;
    while (!queue.empty()) {
      const auto [dist, k] = queue.top();
      queue.pop();
      if (search_done_[k] == epoch_ || dist > search_dist_[k]) continue;
      search_done_[k] = epoch_;
      if (k == t) return search_cov_[k];
      if (++pops > options_.max_search_nodes) break;
      auto relax = [&](int edge_index, int next) {
        if (next > newest) return;
        if (search_epoch_[next] == epoch_ && search_done_[next] == epoch_) return;
        const Se2Edge& edge = problem_.edges[edge_index];
        const Pose2 T_k_next = Between(estimate_[k], estimate_[next]);
        const Eigen::Matrix3d A = Adjoint(Inverse(T_k_next));
        Eigen::Matrix3d cov = A * search_cov_[k] * A.transpose();
        if (edge.to.value() == next) {
          cov += covariance_[edge_index];
        } else {
          const Eigen::Matrix3d B = Adjoint(Inverse(T_k_next));
          cov += B * covariance_[edge_index] * B.transpose();
        }
        const double d = cov(0, 0) + cov(1, 1);
        if (search_epoch_[next] != epoch_ || d < search_dist_[next]) {
          search_epoch_[next] = epoch_;
          search_done_[next] = 0;
          search_dist_[next] = d;
          search_cov_[next] = cov;
          queue.push({d, next});
        }
      };
      if (k > 0 && odometry_into_[k] >= 0) relax(odometry_into_[k], k - 1);
      if (k + 1 < problem_.num_nodes() && odometry_into_[k + 1] >= 0) {
        relax(odometry_into_[k + 1], k + 1);
      }
      for (int edge_index : adjacency_[k]) {
        const Se2Edge& edge = problem_.edges[edge_index];
        relax(edge_index,
              static_cast<int>(edge.from.value() == k ? edge.to.value() : edge.from.value()));
      }
    }
    // Not reached within the cap (or disconnected): the odometry chain.
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    const int lo = std::min(f, t), hi = std::max(f, t);
    for (int k = lo + 1; k <= hi; ++k) {
      if (odometry_into_[k] < 0) return 1e12 * Eigen::Matrix3d::Identity();
      const Eigen::Matrix3d A = Adjoint(Inverse(Between(estimate_[k - 1], estimate_[k])));
      cov = A * cov * A.transpose() + covariance_[odometry_into_[k]];
    }
    if (f > t) {  // The chain ran t -> f; express X_f^-1 X_t's uncertainty in t.
      const Eigen::Matrix3d A = Adjoint(Between(estimate_[t], estimate_[f]));
      cov = A * cov * A.transpose();
    }
    return cov;
  }

  ceres::ResidualBlockId AddLoop(int edge_index) {
    const Se2Edge& edge = problem_.edges[edge_index];
    adjacency_[edge.from.value()].push_back(edge_index);
    adjacency_[edge.to.value()].push_back(edge_index);
    return ceres_problem_->AddResidualBlock(new Se2EdgeAnalyticCost(edge), nullptr,
                                            parameters_[edge.from.value()].data(),
                                            parameters_[edge.to.value()].data());
  }

  void RemoveLoop(int edge_index, ceres::ResidualBlockId id) {
    const Se2Edge& edge = problem_.edges[edge_index];
    for (int node : {static_cast<int>(edge.from.value()), static_cast<int>(edge.to.value())}) {
      auto& list = adjacency_[node];
      list.erase(std::remove(list.begin(), list.end(), edge_index), list.end());
    }
    ceres_problem_->RemoveResidualBlock(id);
  }

  // Warm least squares over odometry up to `newest` and the accepted loops.
  void Resolve(int newest) {
    for (int k = solved_upto_ + 1; k <= newest; ++k) {
      if (odometry_into_[k] < 0) continue;
      ceres_problem_->AddResidualBlock(new Se2EdgeAnalyticCost(problem_.edges[odometry_into_[k]]),
                                       nullptr, parameters_[k - 1].data(), parameters_[k].data());
    }
    if (!gauge_set_ && ceres_problem_->HasParameterBlock(parameters_[0].data())) {
      ceres_problem_->SetParameterBlockConstant(parameters_[0].data());
      gauge_set_ = true;
    }
    solved_upto_ = std::max(solved_upto_, newest);
    for (int k = 0; k <= solved_upto_; ++k) {
      parameters_[k] = {estimate_[k].x, estimate_[k].y, estimate_[k].theta};
    }
    ceres::Solver::Options solver;
    solver.minimizer_type = ceres::TRUST_REGION;
    solver.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
    solver.initial_trust_region_radius = 1e12;
    solver.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    solver.max_num_iterations = options_.resolve_max_iterations;
    solver.function_tolerance = 1e-6;
    solver.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    ceres::Solve(solver, ceres_problem_.get(), &summary);
    // A posteriori variance factor, shrunk toward the prior while the graph
    // has little redundancy.
    const double dof =
        std::max(0, summary.num_residuals_reduced - summary.num_effective_parameters_reduced);
    const double k0 = options_.variance_factor_prior_dof;
    variance_factor_ =
        std::clamp((2.0 * summary.final_cost + k0 * options_.variance_factor_prior) / (dof + k0),
                   options_.min_variance_factor, options_.variance_factor_prior);
    for (int k = 0; k <= solved_upto_; ++k) {
      if (!ceres_problem_->HasParameterBlock(parameters_[k].data())) continue;
      estimate_[k] = {parameters_[k][0], parameters_[k][1], WrapAngle(parameters_[k][2])};
    }
    ChainFrom(solved_upto_);
    ++resolves_;
  }

  void SetEstimate(const std::vector<Pose2>& poses) { estimate_ = poses; }
  void AddAdjacency(int edge_index) {
    const Se2Edge& edge = problem_.edges[edge_index];
    adjacency_[edge.from.value()].push_back(edge_index);
    adjacency_[edge.to.value()].push_back(edge_index);
  }
  std::vector<Pose2> Snapshot() const { return estimate_; }
  void Restore(std::vector<Pose2> poses) { estimate_ = std::move(poses); }

 private:
  // Re-chains odometry after node `from` (the part no solve has seen).
  void ChainFrom(int from) {
    for (int k = from + 1; k < problem_.num_nodes(); ++k) {
      const int e = odometry_into_[k];
      estimate_[k] =
          e < 0 ? estimate_[k - 1] : Compose(estimate_[k - 1], problem_.edges[e].T_from_to);
    }
  }

  const Se2Problem& problem_;
  const IncrementalLoopGateOptions& options_;
  std::vector<int> odometry_into_;  // Edge index of (k-1 -> k), or -1.
  std::vector<Eigen::Matrix3d> covariance_;
  std::vector<std::vector<int>> adjacency_;  // Accepted loops per node.
  std::vector<Pose2> estimate_;
  std::vector<std::array<double, 3>> parameters_;
  std::unique_ptr<ceres::Problem> ceres_problem_;
  int solved_upto_ = 0;
  bool gauge_set_ = false;
  int resolves_ = 0;
  double variance_factor_ = options_.variance_factor_prior;
  // Dijkstra scratch, reused across searches (epoch-stamped).
  std::vector<Eigen::Matrix3d> search_cov_;
  std::vector<double> search_dist_;
  std::vector<int> search_epoch_, search_done_;
  int epoch_ = 0;
};

}  // namespace

absl::Status IncrementalLoopGateOptions::Validate() const {
  if (!(accept_chi2 > 0.0) || !(resolve_chi2 >= 0.0) || !(quarantine_chi2 > 0.0)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "IncrementalLoopGateOptions: accept_chi2 (%g) and quarantine_chi2 (%g) must be > 0, "
        "resolve_chi2 (%g) >= 0",
        accept_chi2, quarantine_chi2, resolve_chi2));
  }
  if (!(variance_factor_prior > 0.0) || !(min_variance_factor > 0.0) ||
      min_variance_factor > variance_factor_prior || !(variance_factor_prior_dof > 0.0)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("IncrementalLoopGateOptions: need 0 < min_variance_factor (%g) <= "
                        "variance_factor_prior (%g) and variance_factor_prior_dof (%g) > 0",
                        min_variance_factor, variance_factor_prior, variance_factor_prior_dof));
  }
  if (resolve_max_iterations < 1 || max_search_nodes < 1) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "IncrementalLoopGateOptions: resolve_max_iterations (%d) and max_search_nodes (%d) "
        "must be >= 1",
        resolve_max_iterations, max_search_nodes));
  }
  return absl::OkStatus();
}

absl::StatusOr<IncrementalLoopGateResult> GateLoopsIncrementally(
    const Se2Problem& problem, const IncrementalLoopGateOptions& options,
    const std::vector<bool>* candidates) {
  if (candidates != nullptr && candidates->size() != problem.edges.size()) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "GateLoopsIncrementally: candidates has %d entries for %d edges",
        static_cast<int>(candidates->size()), static_cast<int>(problem.edges.size())));
  }
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  if (absl::Status s = problem.Validate(); !s.ok()) return s;
  IncrementalLoopGateResult result;
  result.keep.assign(problem.edges.size(), true);
  if (problem.num_nodes() == 0) return result;

  std::vector<int> loops;
  for (size_t k = 0; k < problem.edges.size(); ++k) {
    if (!IsOdometryEdge(problem.edges[k])) loops.push_back(static_cast<int>(k));
  }
  auto newer = [&](int k) {
    return std::max(problem.edges[k].from.value(), problem.edges[k].to.value());
  };
  std::stable_sort(loops.begin(), loops.end(), [&](int a, int b) { return newer(a) < newer(b); });

  Walk walk(problem, options);
  std::vector<IncrementalLoopDecision> decisions(problem.edges.size());
  std::vector<int> accepted;  // Edge indices, in acceptance order.
  for (int k : loops) {
    const Se2Edge& edge = problem.edges[k];
    const int newest = static_cast<int>(newer(k));
    if (candidates != nullptr && !(*candidates)[k]) {
      decisions[k].edge = k;
      result.keep[k] = false;
      continue;
    }
    decisions[k].tested = true;
    const std::vector<Pose2>& x = walk.estimate();
    const Eigen::Vector3d e = Se2EdgeError(edge, x[edge.from.value()], x[edge.to.value()]);
    IncrementalLoopDecision& d = decisions[k];
    d.edge = k;
    const double scale = walk.variance_factor();
    d.own_chi2 = e.dot(edge.information * e);
    d.chi2 = d.own_chi2 / scale;
    if (d.chi2 >= options.accept_chi2) {
      ++result.searches;
      const Eigen::Matrix3d cov = walk.PathCovariance(static_cast<int>(edge.from.value()),
                                                      static_cast<int>(edge.to.value()), newest);
      const Eigen::Matrix3d S = edge.information.inverse() + cov;
      d.chi2 = e.dot(S.inverse() * e) / scale;
    }
    if (d.chi2 >= options.accept_chi2) {
      result.keep[k] = false;
      continue;
    }
    const ceres::ResidualBlockId id = walk.AddLoop(k);
    d.accepted = true;
    if (d.own_chi2 < options.resolve_chi2) {
      accepted.push_back(k);
      continue;
    }
    // A correcting loop: re-solve, and convict it if it breaks earlier ones.
    std::vector<double> before(accepted.size());
    for (size_t a = 0; a < accepted.size(); ++a) {
      before[a] = Se2EdgeChi2(problem.edges[accepted[a]], walk.estimate());
    }
    std::vector<Pose2> snapshot = walk.Snapshot();
    walk.Resolve(newest);
    bool breaks = false;
    for (size_t a = 0; a < accepted.size() && !breaks; ++a) {
      const double after = Se2EdgeChi2(problem.edges[accepted[a]], walk.estimate());
      breaks = after >= options.quarantine_chi2 && before[a] < options.quarantine_chi2;
    }
    if (breaks) {
      walk.RemoveLoop(k, id);
      walk.Restore(std::move(snapshot));
      d.accepted = false;
      d.burst_rejected = true;
      result.keep[k] = false;
      ++result.bursts_rejected;
      continue;
    }
    accepted.push_back(k);
  }
  result.resolves = walk.resolves();
  result.variance_factor = walk.variance_factor();
  result.poses = walk.estimate();
  for (int k : loops) result.decisions.push_back(decisions[k]);
  std::sort(result.decisions.begin(), result.decisions.end(),
            [](const IncrementalLoopDecision& a, const IncrementalLoopDecision& b) {
              return a.edge < b.edge;
            });
  return result;
}

absl::StatusOr<std::vector<double>> PathChi2AtSolution(const Se2Problem& problem,
                                                       const std::vector<bool>& keep,
                                                       const std::vector<Pose2>& poses,
                                                       double variance_factor,
                                                       const std::vector<int>& edges,
                                                       const IncrementalLoopGateOptions& options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  if (keep.size() != problem.edges.size() || poses.size() != problem.poses.size() ||
      !(variance_factor > 0.0)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "PathChi2AtSolution: keep (%d) must match edges (%d), poses (%d) nodes (%d), and "
        "variance_factor (%g) be > 0",
        static_cast<int>(keep.size()), static_cast<int>(problem.edges.size()),
        static_cast<int>(poses.size()), problem.num_nodes(), variance_factor));
  }
  Walk walk(problem, options);
  walk.SetEstimate(poses);
  for (size_t k = 0; k < problem.edges.size(); ++k) {
    if (keep[k] && !IsOdometryEdge(problem.edges[k])) walk.AddAdjacency(static_cast<int>(k));
  }
  std::vector<double> chi2;
  chi2.reserve(edges.size());
  for (int k : edges) {
    if (k < 0 || k >= static_cast<int>(problem.edges.size()) || keep[k]) {
      return absl::InvalidArgumentError(
          absl::StrFormat("PathChi2AtSolution: edge %d is out of range or kept", k));
    }
    const Se2Edge& edge = problem.edges[k];
    const Eigen::Vector3d e = Se2EdgeError(edge, poses[edge.from.value()], poses[edge.to.value()]);
    const Eigen::Matrix3d S =
        edge.information.inverse() + walk.PathCovariance(static_cast<int>(edge.from.value()),
                                                         static_cast<int>(edge.to.value()),
                                                         problem.num_nodes() - 1);
    chi2.push_back(e.dot(S.inverse() * e) / variance_factor);
  }
  return chi2;
}

}  // namespace loopmap
