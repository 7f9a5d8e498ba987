#include "core/graph/optimizer/outlier_rejection.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <memory>

#include "absl/strings/str_format.h"
#include "core/graph/optimizer/path_chi2_tester.h"
#include "core/graph/optimizer/se2_gauss_newton.h"

namespace loopmap {
namespace {

double Seconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Odometry plus the loops with keep[k].
Se2Problem Subproblem(const Se2Problem& problem, const std::vector<bool>& keep) {
  Se2Problem out;
  out.poses = problem.poses;
  out.fixed = problem.fixed;
  for (size_t k = 0; k < problem.edges.size(); ++k) {
    if (keep[k]) out.edges.push_back(problem.edges[k]);
  }
  return out;
}

}  // namespace

std::string_view LoopStageName(LoopStage stage) {
  switch (stage) {
    case LoopStage::kGate:
      return "gate";
    case LoopStage::kRobustSolve:
      return "robust-solve";
    case LoopStage::kReadmission:
      return "readmission";
    case LoopStage::kPostSolveCheck:
      return "post-solve-check";
    case LoopStage::kIncremental:
      return "incremental";
  }
  return "unknown";
}

absl::Status OutlierRejectionOptions::Validate() const {
  if (method != Method::kGateRobust && method != Method::kIncremental) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "OutlierRejectionOptions.method %d is not a Method", static_cast<int>(method)));
  }
  if (method == Method::kIncremental) {
    if (absl::Status s = incremental.Validate(); !s.ok()) return s;
  }
  if (use_gate) {
    if (absl::Status s = gate.Validate(); !s.ok()) return s;
  }
  if (absl::Status s = robust.Validate(); !s.ok()) return s;
  if (!(accept_chi2 > 0.0) || !(quarantine_chi2 > 0.0)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("OutlierRejectionOptions.accept_chi2 (%g) and quarantine_chi2 (%g) "
                        "must be > 0",
                        accept_chi2, quarantine_chi2));
  }
  if (!(quarantine_normalised_chi2 > 0.0)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("OutlierRejectionOptions.quarantine_normalised_chi2 must be > 0, got %g",
                        quarantine_normalised_chi2));
  }
  if (!(max_loop_error_m >= 0.0)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("OutlierRejectionOptions.max_loop_error_m must be >= 0 (0 = off), got %g",
                        max_loop_error_m));
  }
  if (max_post_rounds < 0) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "OutlierRejectionOptions.max_post_rounds must be >= 0, got %d", max_post_rounds));
  }
  if (update_max_iterations < 1 || preview_max_iterations < 0) {
    return absl::InvalidArgumentError(
        absl::StrFormat("OutlierRejectionOptions.update_max_iterations (%d) must be >= 1 and "
                        "preview_max_iterations (%d) >= 0",
                        update_max_iterations, preview_max_iterations));
  }
  return final_solver.Validate();
}

namespace {

// Stages 1 and 2 of Method::kIncremental: the pairwise gate (if used), then
// the walk in time order. Fills the verdicts and counters; returns the walk's
// estimate.
absl::StatusOr<std::vector<Pose2>> GateAndWalk(const Se2Problem& problem,
                                               const OutlierRejectionOptions& options,
                                               std::chrono::steady_clock::time_point start,
                                               OutlierRejectionResult& result) {
  const size_t num_edges = problem.edges.size();
  std::vector<bool> candidates(num_edges, true);
  std::vector<int> partners(num_edges, 0);
  if (options.use_gate) {
    absl::StatusOr<LoopGateResult> gate = GateLoopClosures(problem, options.gate);
    if (!gate.ok()) return gate.status();
    candidates = gate->keep;
    partners = gate->partners;
  }
  absl::StatusOr<IncrementalLoopGateResult> walk =
      GateLoopsIncrementally(problem, options.incremental, &candidates);
  if (!walk.ok()) return walk.status();
  result.keep = walk->keep;
  result.incremental_resolves = walk->resolves;
  result.incremental_freed_nodes = walk->freed_nodes;
  result.incremental_searches = walk->searches;
  result.incremental_nearby_path_rejected = walk->nearby_path_rejected;
  result.variance_factor = walk->variance_factor;
  for (const IncrementalLoopDecision& d : walk->decisions) {
    LoopVerdict v;
    v.edge = d.edge;
    v.kept = d.accepted;
    v.stage = LoopStage::kIncremental;
    v.robust_chi2 = d.chi2;
    v.gate_partners = partners[d.edge];
    if (!d.tested) {
      v.stage = LoopStage::kGate;
      v.reason = absl::StrFormat("%d consistent partners < %d in the pairwise gate",
                                 partners[d.edge], options.gate.min_consistent_partners);
      ++result.gate_rejected;
    } else if (d.accepted) {
      v.reason = absl::StrFormat("path chi2 %.3g < %.4g in time order (own chi2 %.3g)", d.chi2,
                                 options.incremental.accept_chi2, d.own_chi2);
    } else if (d.burst_rejected) {
      v.reason = absl::StrFormat(
          "path chi2 %.3g passed in time order, but its re-solve broke an earlier accepted "
          "loop (chi2 >= %.4g)",
          d.chi2, options.incremental.quarantine_chi2);
      ++result.incremental_rejected;
    } else {
      v.reason = absl::StrFormat("path chi2 %.4g >= %.4g in time order (own chi2 %.4g)", d.chi2,
                                 options.incremental.accept_chi2, d.own_chi2);
      ++result.incremental_rejected;
    }
    result.verdicts.push_back(std::move(v));
  }
  result.loops = static_cast<int>(result.verdicts.size());
  result.gate_seconds = Seconds(start);
  return std::move(walk->poses);
}

// Stages 1 to 3 of the batch method: the pairwise gate, a robust solve over
// the loops it kept, and every loop judged against that solution. Fills the
// verdicts and counters; returns the robust solution.
absl::StatusOr<std::vector<Pose2>> GateSolveAndJudge(const Se2Problem& problem,
                                                     const OutlierRejectionOptions& options,
                                                     std::chrono::steady_clock::time_point start,
                                                     OutlierRejectionResult& result) {
  const size_t num_edges = problem.edges.size();
  // Stage 1: pairwise gate.
  std::vector<bool> gated(num_edges, true);
  std::vector<int> partners(num_edges, 0);
  if (options.use_gate) {
    absl::StatusOr<LoopGateResult> gate = GateLoopClosures(problem, options.gate);
    if (!gate.ok()) return gate.status();
    gated = gate->keep;
    partners = gate->partners;
  }
  result.gate_seconds = Seconds(start);

  // Stage 2: robust solve over the gated loops.
  const auto robust_start = std::chrono::steady_clock::now();
  absl::StatusOr<RobustSolveResult> robust =
      SolveSe2Robust(Subproblem(problem, gated), options.robust);
  if (!robust.ok()) return robust.status();
  result.robust_seconds = Seconds(robust_start);

  // Stage 3: every loop against the robust solution.
  result.keep.assign(num_edges, true);
  for (size_t k = 0; k < num_edges; ++k) {
    const Se2Edge& edge = problem.edges[k];
    if (IsOdometryEdge(edge)) continue;
    LoopVerdict v;
    v.edge = static_cast<int>(k);
    v.gate_partners = partners[k];
    v.robust_chi2 = Se2EdgeChi2(edge, robust->poses);
    v.kept = v.robust_chi2 < options.accept_chi2;
    if (v.kept) {
      v.stage = LoopStage::kReadmission;
      v.reason =
          absl::StrFormat("chi2 %.3g < %.4g at the robust solution%s", v.robust_chi2,
                          options.accept_chi2, gated[k] ? "" : " (readmitted after the gate)");
    } else if (!gated[k]) {
      v.stage = LoopStage::kGate;
      v.reason = absl::StrFormat(
          "%d consistent partners < %d in the pairwise gate; chi2 %.4g >= %.4g at the robust "
          "solution",
          partners[k], options.gate.min_consistent_partners, v.robust_chi2, options.accept_chi2);
      ++result.gate_rejected;
    } else {
      v.stage = LoopStage::kRobustSolve;
      v.reason = absl::StrFormat("chi2 %.4g >= %.4g at the robust solution", v.robust_chi2,
                                 options.accept_chi2);
      ++result.robust_rejected;
    }
    result.keep[k] = v.kept;
    result.verdicts.push_back(std::move(v));
  }
  result.loops = static_cast<int>(result.verdicts.size());
  return robust->poses;
}

// Stage 4: warm least squares over the accepted loops, then rounds of
// quarantine and readmission at each solution until nothing changes.
class FinalRounds {
 public:
  FinalRounds(const Se2Problem& problem, const OutlierRejectionOptions& options,
              OutlierRejectionResult& result, std::vector<Pose2>& poses)
      : problem_(problem),
        options_(options),
        result_(result),
        poses_(poses),
        incremental_(options.method == OutlierRejectionOptions::Method::kIncremental),
        readmit_chi2_(options.accept_chi2),
        held_(problem.poses.size(), false) {
    final_options_.kernel = RobustKernel::kNone;
    final_options_.solver = options.final_solver;
    if (problem.fixed.empty()) {
      if (!held_.empty()) held_[0] = true;
    } else {
      for (NodeId id : problem.fixed) held_[id.value()] = true;
    }
  }

  absl::Status Run() {
    if (incremental_ && options_.max_post_rounds > 0) {
      absl::StatusOr<int> readmitted = ReadmitByPath(PendingByOwnChi2(), "the walk's estimate");
      if (!readmitted.ok()) return readmitted.status();
      result_.pre_solve_readmitted = *readmitted;
      if (options_.preview_max_iterations > 0) {
        if (absl::Status s = Solve(options_.preview_max_iterations); !s.ok()) return s;
        readmitted = ReadmitByPath(PendingByOwnChi2(), "the preview solution");
        if (!readmitted.ok()) return readmitted.status();
        result_.pre_solve_readmitted += *readmitted;
      }
    }
    for (int round = 0;; ++round) {
      absl::StatusOr<bool> changed = Round(round);
      if (!changed.ok()) return changed.status();
      if (!*changed) return absl::OkStatus();
    }
  }

 private:
  // Readmits, by the path test at poses_, the rejected loops whose own chi2
  // there (v.chi2, current) is below readmit_chi2_. `where` names the
  // estimate.
  absl::StatusOr<int> ReadmitByPath(const std::vector<LoopVerdict*>& pending,
                                    const std::string& where) {
    if (pending.empty()) return 0;
    // The path only adds covariance, so its chi2 is at most the loop's own
    // (divided by sigma0^2): a loop passing on its own needs no search (M3500
    // 1000 random: most of the ~800 at the walk's estimate).
    std::vector<double> chi2(pending.size());
    std::vector<int> edges;
    std::vector<size_t> searched;
    for (size_t p = 0; p < pending.size(); ++p) {
      chi2[p] = pending[p]->chi2 / result_.variance_factor;
      if (chi2[p] < options_.incremental.accept_chi2) continue;
      edges.push_back(pending[p]->edge);
      searched.push_back(p);
    }
    if (!edges.empty()) {
      if (path_tester_ == nullptr) {
        path_tester_ = std::make_unique<PathChi2Tester>(problem_, options_.incremental);
      }
      absl::StatusOr<std::vector<double>> path =
          path_tester_->Chi2(result_.keep, poses_, result_.variance_factor, edges);
      if (!path.ok()) return path.status();
      for (size_t i = 0; i < searched.size(); ++i) chi2[searched[i]] = (*path)[i];
    }
    int readmitted = 0;
    for (size_t p = 0; p < pending.size(); ++p) {
      LoopVerdict& v = *pending[p];
      if (chi2[p] >= options_.incremental.accept_chi2) continue;
      if (v.stage == LoopStage::kGate) --result_.gate_rejected;
      if (v.stage == LoopStage::kIncremental) --result_.incremental_rejected;
      v.kept = true;
      v.stage = LoopStage::kReadmission;
      v.reason = absl::StrFormat("path chi2 %.3g < %.4g at %s (own chi2 %.3g)", chi2[p],
                                 options_.incremental.accept_chi2, where, v.chi2);
      result_.keep[v.edge] = true;
      ++readmitted;
    }
    return readmitted;
  }

  // The rejected loops whose own chi2 at poses_ is below readmit_chi2_.
  std::vector<LoopVerdict*> PendingByOwnChi2() {
    std::vector<LoopVerdict*> pending;
    for (LoopVerdict& v : result_.verdicts) {
      if (v.kept) continue;
      v.chi2 = Se2EdgeChi2(problem_.edges[v.edge], poses_);
      if (v.chi2 < readmit_chi2_) pending.push_back(&v);
    }
    return pending;
  }

  // One solve of odometry + the loops with result_.keep, from and into
  // poses_. With reuse_factorisation every solve shares one Se2GaussNewton:
  // a round that only quarantines keeps the symbolic factorisation, and one
  // that readmits re-analyses into the memory the last one used. (Holding
  // the loops a round may readmit in the first pattern did not pay: on M3500
  // the lonely true loops readmitted after the first solve score up to ~500
  // at the walk's estimate, so the pattern missed some at any useful bound.)
  absl::Status Solve(int max_iterations) {
    ++result_.final_solves;
    if (options_.reuse_factorisation &&
        options_.final_solver.method == Se2OptimizerOptions::Method::kLevenbergMarquardt) {
      std::vector<int> active;
      for (size_t k = 0; k < problem_.edges.size(); ++k) {
        if (result_.keep[k]) active.push_back(static_cast<int>(k));
      }
      Se2GaussNewtonOptions gn = Se2GaussNewtonOptions::From(options_.final_solver);
      gn.max_iterations = max_iterations;
      absl::StatusOr<Se2GaussNewtonSummary> solved =
          gauss_newton_.Solve(problem_.edges, active, held_, gn, &poses_);
      if (!solved.ok()) return solved.status();
      result_.final_iterations += solved->iterations;
      result_.final_pattern_reuses += solved->reused_pattern ? 1 : 0;
      return absl::OkStatus();
    }
    final_options_.solver.max_iterations = max_iterations;
    absl::StatusOr<RobustSolveResult> solved =
        SolveSe2Robust(Subproblem(problem_, result_.keep), final_options_, &poses_);
    if (!solved.ok()) return solved.status();
    poses_ = std::move(solved->poses);
    result_.final_iterations += solved->iterations;
    return absl::OkStatus();
  }

  // One round: solve, then quarantine the accepted loops that fail at the
  // solution and readmit rejected ones that pass. True when it changed any.
  absl::StatusOr<bool> Round(int round) {
    const int max_iterations =
        round == 0 ? options_.final_solver.max_iterations
                   : std::min(options_.final_solver.max_iterations, options_.update_max_iterations);
    if (absl::Status s = Solve(max_iterations); !s.ok()) return s;
    int quarantined = 0, readmitted = 0;
    std::vector<LoopVerdict*> pending;
    for (LoopVerdict& v : result_.verdicts) {
      const Se2Edge& edge = problem_.edges[v.edge];
      const Eigen::Vector3d e =
          Se2EdgeError(edge, poses_[edge.from.value()], poses_[edge.to.value()]);
      v.chi2 = e.dot(edge.information * e);
      v.error_m = e.head<2>().norm();
      v.error_rad = std::abs(e.z());
      if (!v.kept) {
        // A loop rejected at a worse solution gets another chance at a better
        // one (a lonely true loop the gate dropped can move the optimum).
        if (v.stage == LoopStage::kPostSolveCheck || round >= options_.max_post_rounds ||
            v.chi2 >= readmit_chi2_) {
          continue;
        }
        if (incremental_) {
          pending.push_back(&v);
          continue;
        }
        if (v.stage == LoopStage::kGate) --result_.gate_rejected;
        if (v.stage == LoopStage::kRobustSolve) --result_.robust_rejected;
        v.kept = true;
        v.stage = LoopStage::kReadmission;
        v.reason = absl::StrFormat("chi2 %.3g < %.4g at the final solution of round %d", v.chi2,
                                   readmit_chi2_, round + 1);
        result_.keep[v.edge] = true;
        ++readmitted;
        continue;
      }
      const bool normalised_fails =
          incremental_ && v.chi2 >= options_.quarantine_normalised_chi2 * result_.variance_factor;
      const bool chi2_fails = v.chi2 >= options_.quarantine_chi2 || normalised_fails;
      const bool error_fails =
          options_.max_loop_error_m > 0 && v.error_m > options_.max_loop_error_m;
      if (!chi2_fails && !error_fails) continue;
      if (round >= options_.max_post_rounds) continue;  // Reported by its numbers only.
      v.kept = false;
      v.stage = LoopStage::kPostSolveCheck;
      v.reason = normalised_fails && v.chi2 < options_.quarantine_chi2
                     ? absl::StrFormat(
                           "chi2 %.4g / sigma0^2 %.4g = %.4g >= %.4g at the final solution "
                           "(round %d)",
                           v.chi2, result_.variance_factor, v.chi2 / result_.variance_factor,
                           options_.quarantine_normalised_chi2, round + 1)
                 : chi2_fails
                     ? absl::StrFormat("chi2 %.4g >= %.4g at the final solution (round %d)", v.chi2,
                                       options_.quarantine_chi2, round + 1)
                     : absl::StrFormat(
                           "translation error %.3g m > %.3g m at the final "
                           "solution (round %d)",
                           v.error_m, options_.max_loop_error_m, round + 1);
      result_.keep[v.edge] = false;
      ++quarantined;
    }
    absl::StatusOr<int> path_readmitted =
        ReadmitByPath(pending, absl::StrFormat("the final solution of round %d", round + 1));
    if (!path_readmitted.ok()) return path_readmitted.status();
    readmitted += *path_readmitted;
    result_.quarantined += quarantined;
    return quarantined != 0 || readmitted != 0;
  }

  const Se2Problem& problem_;
  const OutlierRejectionOptions& options_;
  OutlierRejectionResult& result_;
  std::vector<Pose2>& poses_;
  // kIncremental: a rejected loop is readmitted by the walk's own test
  // (path covariance, sigma0^2), not by its stated information alone, which
  // lets in false loops lying within ~0.8 m of the truth (measured: 10 of
  // 1000 local on M3500) yet drops lonely true ones.
  const bool incremental_;
  const double readmit_chi2_;
  RobustSolveOptions final_options_;
  std::unique_ptr<PathChi2Tester> path_tester_;  // Built on first use.
  Se2GaussNewton gauss_newton_;
  std::vector<bool> held_;
};

}  // namespace

absl::StatusOr<OutlierRejectionResult> RejectOutlierLoops(const Se2Problem& problem,
                                                          const OutlierRejectionOptions& options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  if (absl::Status s = problem.Validate(); !s.ok()) return s;
  const auto start = std::chrono::steady_clock::now();
  OutlierRejectionResult result;
  absl::StatusOr<std::vector<Pose2>> poses =
      options.method == OutlierRejectionOptions::Method::kIncremental
          ? GateAndWalk(problem, options, start, result)
          : GateSolveAndJudge(problem, options, start, result);
  if (!poses.ok()) return poses.status();

  const auto final_start = std::chrono::steady_clock::now();
  if (absl::Status s = FinalRounds(problem, options, result, *poses).Run(); !s.ok()) return s;
  result.final_seconds = Seconds(final_start);
  result.poses = *std::move(poses);
  for (size_t k = 0; k < problem.edges.size(); ++k) {
    if (result.keep[k]) result.final_chi2 += Se2EdgeChi2(problem.edges[k], result.poses);
  }
  for (const LoopVerdict& v : result.verdicts) result.kept += v.kept ? 1 : 0;
  result.total_seconds = Seconds(start);
  return result;
}

}  // namespace loopmap
