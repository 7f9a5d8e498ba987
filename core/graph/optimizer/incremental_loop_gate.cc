#include "core/graph/optimizer/incremental_loop_gate.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <utility>
#include <vector>

#include "Eigen/Core"
#include "Eigen/LU"
#include "absl/strings/str_format.h"
#include "core/graph/optimizer/path_covariance_search.h"
#include "core/graph/optimizer/robust_se2_solver.h"
#include "core/graph/optimizer/se2_gauss_newton.h"

namespace loopmap {
namespace {

// The walk's mutable state: estimate, adjacency of the accepted graph, the
// re-solves' Se2GaussNewton, the search's scratch.
class Walk {
 public:
  Walk(const Se2Problem& problem, const IncrementalLoopGateOptions& options)
      : problem_(problem), options_(options), paths_(problem, estimate_, options.max_search_nodes) {
    const int n = problem.num_nodes();
    estimate_.resize(n);
    estimate_[0] = problem.poses[0];
    ChainFrom(0);
    paths_.Changed(0);
    held_.assign(n, false);
    loop_window_epoch_.assign(problem.edges.size(), 0);
    edge_chi2_.assign(problem.edges.size(), 0.0);
  }

  // Valid up to the last EnsureChained: nodes past the solved graph follow
  // odometry from its newest node, chained only when the walk reaches them
  // (re-chaining the whole tail after each of ~70 re-solves was ~5 % of the
  // walk on M3500).
  const std::vector<Pose2>& estimate() const { return estimate_; }
  void EnsureChained(int upto) {
    for (int k = chained_upto_ + 1; k <= upto; ++k) {
      const int e = paths_.odometry_into(k);
      estimate_[k] =
          e < 0 ? estimate_[k - 1] : Compose(estimate_[k - 1], problem_.edges[e].T_from_to);
    }
    chained_upto_ = std::max(chained_upto_, upto);
  }
  int resolves() const { return resolves_; }
  int64_t freed_nodes() const { return freed_nodes_; }
  double variance_factor() const { return variance_factor_; }

  PathCovarianceSearch& paths() { return paths_; }

  void AddLoop(int edge_index) {
    paths_.AddLoop(edge_index);
    accepted_loops_.push_back(edge_index);
    SetEdgeChi2(edge_index, Se2EdgeChi2(problem_.edges[edge_index], estimate_));
  }

  void RemoveLoop(int edge_index) {
    paths_.RemoveLoop(edge_index);
    accepted_loops_.erase(std::remove(accepted_loops_.begin(), accepted_loops_.end(), edge_index),
                          accepted_loops_.end());
    SetEdgeChi2(edge_index, 0.0);
  }

  // Warm least squares over odometry up to `newest` and the accepted loops,
  // with the nodes before `oldest_free` (and node 0, the gauge) held
  // constant. The problem holds only the edges touching a free node, so its
  // cost (set-up, ordering, factorisation) scales with the free part.
  absl::Status Resolve(int newest, int oldest_free, bool update_variance_factor) {
    for (int k = solved_upto_ + 1; k <= newest; ++k) {  // Odometry joining the graph.
      if (paths_.odometry_into(k) < 0) continue;
      ++graph_edges_;
      SetEdgeChi2(paths_.odometry_into(k),
                  Se2EdgeChi2(problem_.edges[paths_.odometry_into(k)], estimate_));
    }
    solved_upto_ = std::max(solved_upto_, newest);
    oldest_free = std::max(oldest_free, 1);
    freed_nodes_ += newest - oldest_free + 1;
    std::vector<int> window_edges;
    ++window_epoch_;
    for (int k = oldest_free; k <= newest; ++k) {
      if (paths_.odometry_into(k) >= 0) window_edges.push_back(paths_.odometry_into(k));
      for (int edge_index : paths_.loops_at(k)) {
        if (loop_window_epoch_[edge_index] == window_epoch_) continue;
        loop_window_epoch_[edge_index] = window_epoch_;
        window_edges.push_back(edge_index);
      }
    }
    std::fill(held_.begin(), held_.end(), false);
    for (int k = 0; k < oldest_free; ++k) held_[k] = true;
    Se2GaussNewtonOptions solver;
    solver.max_iterations = options_.resolve_max_iterations;
    solver.function_tolerance = 1e-6;
    solver.parameter_tolerance = 1e-8;  // Ceres' defaults, as before.
    solver.gradient_tolerance = 1e-10;
    absl::StatusOr<Se2GaussNewtonSummary> solved =
        gauss_newton_.Solve(problem_.edges, window_edges, held_, solver, &estimate_);
    if (!solved.ok()) return solved.status();
    chained_upto_ = solved_upto_;  // The tail is chained again on demand.
    paths_.Changed(oldest_free);
    ++resolves_;
    // A posteriori variance factor over the whole accepted graph (the solve
    // saw only its free part; the other edges' chi2 is cached), shrunk
    // toward the prior while the graph has little redundancy. Only a full
    // re-solve's is an optimum's (see windowed_resolves).
    for (int edge_index : window_edges) {
      SetEdgeChi2(edge_index, Se2EdgeChi2(problem_.edges[edge_index], estimate_));
    }
    const double chi2 = chi2_total_;
    const int edges = graph_edges_ + static_cast<int>(accepted_loops_.size());
    const double dof = std::max(0, 3 * edges - 3 * solved_upto_);
    const double k0 = options_.variance_factor_prior_dof;
    if (update_variance_factor) {
      variance_factor_ = std::clamp((chi2 + k0 * options_.variance_factor_prior) / (dof + k0),
                                    options_.min_variance_factor, options_.variance_factor_prior);
    }
    return absl::OkStatus();
  }

  void SetEstimate(const std::vector<Pose2>& poses) {
    estimate_ = poses;
    chained_upto_ = problem_.num_nodes() - 1;
    paths_.Changed(0);
  }
  struct Saved {
    std::vector<Pose2> poses;
    int chained_upto = 0;
  };
  Saved Snapshot() const { return {estimate_, chained_upto_}; }
  // Back to a snapshot taken before the last Resolve (the graph's edges may
  // have changed since: the cached chi2 is rebuilt). Past the chained part
  // both hold the same stale poses, so the first difference is the
  // Resolve's.
  void Restore(Saved saved) {
    int first = 0;  // The last Resolve changed a suffix.
    while (first < problem_.num_nodes() && SamePose(saved.poses[first], estimate_[first])) {
      ++first;
    }
    estimate_ = std::move(saved.poses);
    chained_upto_ = saved.chained_upto;
    paths_.Changed(first);
    for (int k = 1; k <= solved_upto_; ++k) {
      if (paths_.odometry_into(k) < 0) continue;
      SetEdgeChi2(paths_.odometry_into(k),
                  Se2EdgeChi2(problem_.edges[paths_.odometry_into(k)], estimate_));
    }
    for (int edge_index : accepted_loops_) {
      SetEdgeChi2(edge_index, Se2EdgeChi2(problem_.edges[edge_index], estimate_));
    }
  }

 private:
  void SetEdgeChi2(int edge_index, double chi2) {
    chi2_total_ += chi2 - edge_chi2_[edge_index];
    edge_chi2_[edge_index] = chi2;
  }

  static bool SamePose(const Pose2& a, const Pose2& b) {
    return a.x == b.x && a.y == b.y && a.theta == b.theta;
  }

  // Chains odometry after node `from` (the part no solve has seen).
  void ChainFrom(int from) {
    chained_upto_ = from;
    EnsureChained(problem_.num_nodes() - 1);
  }

  const Se2Problem& problem_;
  const IncrementalLoopGateOptions& options_;
  std::vector<Pose2> estimate_;
  int chained_upto_ = 0;    // estimate_ is current for nodes <= this.
  std::vector<bool> held_;  // Resolve's held nodes.
  Se2GaussNewton gauss_newton_;
  std::vector<int> accepted_loops_;
  // e^T Omega e per edge of the accepted graph at the estimate, and its sum
  // (for the variance factor without a pass over the whole graph).
  std::vector<double> edge_chi2_;
  double chi2_total_ = 0.0;
  int graph_edges_ = 0;                 // Odometry edges among nodes <= solved_upto_.
  std::vector<int> loop_window_epoch_;  // Resolve's dedupe of loops.
  int window_epoch_ = 0;
  int solved_upto_ = 0;
  int resolves_ = 0;
  int64_t freed_nodes_ = 0;
  double variance_factor_ = options_.variance_factor_prior;
  // After estimate_: it reads the estimate.
  PathCovarianceSearch paths_;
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
  if (!(full_resolve_growth > 1.0) || resolve_window_margin < 0) {
    return absl::InvalidArgumentError(
        absl::StrFormat("IncrementalLoopGateOptions: full_resolve_growth (%g) must be > 1 and "
                        "resolve_window_margin (%d) >= 0",
                        full_resolve_growth, resolve_window_margin));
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
  int last_full_newest = 0;   // Newest node of the last full re-solve.
  for (int k : loops) {
    const Se2Edge& edge = problem.edges[k];
    const int newest = static_cast<int>(newer(k));
    if (candidates != nullptr && !(*candidates)[k]) {
      decisions[k].edge = k;
      result.keep[k] = false;
      continue;
    }
    decisions[k].tested = true;
    walk.EnsureChained(newest);
    const std::vector<Pose2>& x = walk.estimate();
    const Eigen::Vector3d e = Se2EdgeError(edge, x[edge.from.value()], x[edge.to.value()]);
    IncrementalLoopDecision& d = decisions[k];
    d.edge = k;
    const double scale = walk.variance_factor();
    d.own_chi2 = e.dot(edge.information * e);
    d.chi2 = d.own_chi2 / scale;
    if (d.chi2 >= options.accept_chi2) {
      const Eigen::Matrix3d loop_cov = edge.information.inverse();
      const int f = static_cast<int>(edge.from.value()), t = static_cast<int>(edge.to.value());
      auto path_rejects = [&](const Eigen::Matrix3d& path_cov) {
        d.chi2 = e.dot((loop_cov + path_cov).inverse() * e) / scale;
        return d.chi2 >= options.accept_chi2;
      };
      // The odometry chain is one of the paths the search weighs, and the
      // most uncertain one a connected graph offers, so a loop failing with
      // its covariance fails with the least-uncertain path too (exactly when
      // the path's covariance is below the chain's in the PSD order; the
      // search minimises translation variance, close to that). A nearby
      // remembered path is tried next (Walk::RejectedByNearbyPath).
      if (path_rejects(walk.paths().ChainCovariance(f, t))) {
        ++result.chain_rejected;
      } else if (walk.paths().RejectedByNearbyPath(f, t, path_rejects)) {
        ++result.nearby_path_rejected;
      } else {
        ++result.searches;
        path_rejects(walk.paths().PathCovariance(f, t, newest));
      }
    }
    if (d.chi2 >= options.accept_chi2) {
      result.keep[k] = false;
      continue;
    }
    walk.AddLoop(k);
    d.accepted = true;
    if (d.own_chi2 < options.resolve_chi2) {
      accepted.push_back(k);
      continue;
    }
    // A correcting loop: re-solve, and convict it if it breaks earlier ones.
    // A full re-solve each time the solved graph has doubled (O(log n) of
    // them) re-optimises the old map and measures sigma0^2; in between, only
    // the nodes since the trajectory was last tied to the map move. None
    // after the first once the graph cannot double again before the walk
    // ends: the caller's final solve re-optimises everything anyway (M3500:
    // the last one, at node 3192 of 3500, was a third of the walk's time).
    int oldest_free = 0;
    const bool doubled = newest >= options.full_resolve_growth * last_full_newest;
    const bool can_double_again =
        last_full_newest == 0 || newest * options.full_resolve_growth <= problem.num_nodes();
    const bool full = !options.windowed_resolves || (doubled && can_double_again);
    if (full) {
      last_full_newest = newest;
      ++result.full_resolves;
    } else {
      oldest_free = static_cast<int>(std::min(edge.from.value(), edge.to.value()));
      if (!accepted.empty()) {
        const int tied = static_cast<int>(newer(accepted.back())) - options.resolve_window_margin;
        oldest_free = std::max(oldest_free, std::min(tied, newest - 1));
      }
    }
    // Only loops with a free node can change.
    std::vector<int> moved;
    std::vector<double> before;
    for (int a : accepted) {
      if (static_cast<int>(newer(a)) < oldest_free) continue;
      moved.push_back(a);
      before.push_back(Se2EdgeChi2(problem.edges[a], walk.estimate()));
    }
    Walk::Saved snapshot = walk.Snapshot();
    if (absl::Status s = walk.Resolve(newest, oldest_free, /*update_variance_factor=*/full);
        !s.ok()) {
      return s;
    }
    bool breaks = false;
    for (size_t a = 0; a < moved.size() && !breaks; ++a) {
      const double after = Se2EdgeChi2(problem.edges[moved[a]], walk.estimate());
      breaks = after >= options.quarantine_chi2 && before[a] < options.quarantine_chi2;
    }
    if (breaks) {
      walk.RemoveLoop(k);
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
  result.freed_nodes = walk.freed_nodes();
  result.variance_factor = walk.variance_factor();
  walk.EnsureChained(problem.num_nodes() - 1);
  result.poses = walk.estimate();
  for (int k : loops) result.decisions.push_back(decisions[k]);
  std::sort(result.decisions.begin(), result.decisions.end(),
            [](const IncrementalLoopDecision& a, const IncrementalLoopDecision& b) {
              return a.edge < b.edge;
            });
  return result;
}

}  // namespace loopmap
