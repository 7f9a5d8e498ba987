// RejectOutlierLoops: decides, for every loop closure of a Se2Problem, whether
// the graph can agree with it, and returns the solution over the kept ones
// with a per-loop verdict (kept / rejected, at which stage, with the numbers).
// Offline: `loopmap optimize --robust` and bench/robust_bench use it; the
// server's own quarantine is the per-closure chi2 test after each solve.
//
// Two methods (OutlierRejectionOptions::method):
//   kIncremental (default): stage 1's gate as a prefilter, then the
//     time-ordered walk of incremental_loop_gate.h replaces stages 2-3 (each
//     loop against the warm-started estimate with its path covariance and a
//     calibrated variance factor); stage 4 as below, except that a rejected
//     loop is readmitted by the walk's path test (first at the walk's
//     estimate, so the converged solve already holds most loops that come
//     back: robust_bench's pre_solve_readmitted), and a kept loop is also
//     quarantined in the graph's own noise units (chi2 / sigma0^2), which
//     is what keeps the last false loops out at 1000 local ones.
//     Accuracy: client/graph_io/robust_m3500_eval_test.cc asserts issue 4's
//     targets on M3500 (seed 1, 10/100/1000 random/local/grouped false
//     loops) and core/graph/optimizer/robust_bicocca_eval_test.cc on real
//     false loops against GPS. Time: bench/robust_bench, against the clean
//     solve of the same graph in the same run (wall and CPU time, --repeat N
//     for the fastest). Where it goes: the walk's re-solves run on
//     Se2GaussNewton, without Ceres' set-up, and most of the rest of the
//     walk is path searches (incremental_loop_gate.h; the bench's searches
//     and nearby_path_rejected); stage 4 (final_ms) is two Se2GaussNewton
//     solves, whose first factorisation writes the factor into fresh memory
//     (page faults, se2_gauss_newton.h), and the readmission path tests.
//   kGateRobust: stages 1-3 below. The gate lets through false loops the
//     walk rejects, grouped ones most, and they slow the robust solve to a
//     large multiple of the clean one (robust_bench --configs
//     gate+dcs,gate+gnc-tls: false_accepted, x_clean_solve).
// kGateRobust pipeline (each stage is cheap because the previous one removed
// what makes the next one slow):
//   1. kGate: the windowed pairwise-consistency gate (loop_consistency_gate.h)
//      keeps loops that agree with a nearby loop. It removes ~99 % of random
//      false loops, ~60 % of local ones, few grouped ones, and ~8 % of the true
//      loops (lonely ones), cheaply (robust_bench's first_stage_ms, with
//      the robust solve).
//   2. kRobustSolve: a robust solve (default DCS, Phi = 1) of odometry + the
//      gated loops. With the bulk of the outliers gone there is little
//      fill-in, so it costs about a clean solve; DCS down-weights the grouped
//      and local false loops the gate let through.
//   3. kReadmission: EVERY loop (gate-rejected ones too) is tested at that
//      solution: chi2 = e^T Omega e with the loop's own information, against
//      accept_chi2. True loops the gate dropped come back; false ones fail.
//   4. kPostSolveCheck: a warm least-squares solve over odometry + accepted
//      loops, then the same test at the final solution; a loop failing it (or
//      whose translation error exceeds max_loop_error_m) is quarantined and the
//      solve repeated, at most max_post_rounds times, each repeat capped at
//      update_max_iterations (it starts at an optimum). A rejected loop that
//      passes accept_chi2 at a final solution is readmitted the same way
//      (on M3500 the ~8 % lonely true loops the gate drops move the optimum by
//      0.67 m RMSE; one of them only passes at the second solution).
// The test uses only the loop's information, not the marginal covariance of
// the two poses: a pose graph's stated information is usually conservative
// (on M3500 the mean chi2 per edge at the optimum is 0.025 for 3 dof), so
// true loops sit far below a chi2_3 quantile while false ones are metres off.
//
// Guarantees: odometry edges are always kept; verdicts lists every loop edge
// in edge order, each with a reason; deterministic. Thread-safety: pure.
#ifndef LOOPMAP_CORE_GRAPH_OPTIMIZER_OUTLIER_REJECTION_H_
#define LOOPMAP_CORE_GRAPH_OPTIMIZER_OUTLIER_REJECTION_H_

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "core/graph/optimizer/incremental_loop_gate.h"
#include "core/graph/optimizer/loop_consistency_gate.h"
#include "core/graph/optimizer/robust_se2_solver.h"
#include "core/graph/optimizer/se2_optimizer.h"
#include "core/graph/optimizer/se2_problem.h"

namespace loopmap {

struct OutlierRejectionOptions {
  enum class Method {
    // Stages 1-3 above: pairwise gate, robust solve, readmission.
    kGateRobust = 1,
    // Stages 1-3 replaced by the time-ordered walk of incremental_loop_gate.h
    // (each loop against the warm-started estimate with its path
    // covariance); stage 4 unchanged.
    kIncremental = 2,
  };
  // Default kIncremental: it meets issue 4's accuracy targets in all 9 M3500
  // configurations and on Bicocca 0.0, while kGateRobust misses several of
  // the nine and fails Bicocca (the evals above assert the default; the
  // Bicocca one prints gate+dcs beside it), and it is faster with many false
  // loops (bench/robust_bench --configs incremental,gate+dcs). kGateRobust
  // keeps more true loops on the clean Bicocca graphs (the eval's rows from
  // threshold 0.5 up).
  Method method = Method::kIncremental;
  // Used by kIncremental.
  IncrementalLoopGateOptions incremental;
  // Default true. False skips stage 1 (the robust solve then sees every loop:
  // exact with DCS but far slower with many false loops). With kIncremental,
  // false walks every loop: worse on Bicocca at 0.0, better at 0.4-0.5
  // (robust_bicocca_eval_test prints "incremental, no prefilter").
  bool use_gate = true;
  LoopGateOptions gate;
  // Default DCS with Phi = 1 from a spanning-tree guess over the gated graph.
  RobustSolveOptions robust;
  // Default 30 (chi2 units, above chi2_3(0.9999) = 21.1). A loop is
  // accepted at the robust solution, or readmitted at a final one, when its
  // chi2 is below this. The solutions exclude the loop under test, so a lonely
  // true loop closing a long odometry cycle scores high: on M3500 loop
  // 3271 -> 3355 scores 21.7 there (0.69 m). Higher admits false loops that
  // happen to lie within ~0.85 m of the truth (at Vertigo's information 42).
  double accept_chi2 = 30.0;
  // Default 16.27. The same test at the final solution (quarantine).
  double quarantine_chi2 = 16.27;
  // kIncremental. Default 11.34 = chi2_3(0.99). Also quarantine a kept loop
  // whose chi2 at the final solution, divided by the walk's sigma0^2, is at
  // or above this: the test in the graph's own noise units (M3500: sigma0^2
  // 0.024, so 0.27 in chi2). Measured on M3500 1000 local: the two false
  // loops the walk keeps (6-9 cm off) score 14.6 and 16.5, the 1954 true
  // loops at most 8.5.
  double quarantine_normalised_chi2 = 11.34;
  // Default 0 = off. Also quarantine a loop whose translation error at the
  // final solution exceeds this many metres (a correction-magnitude bound).
  double max_loop_error_m = 0.0;
  // Default 3. Re-solves after a quarantine or readmission; 0 reports
  // without re-solving.
  int max_post_rounds = 3;
  // Default 2. Iteration cap of the warm solves after the first final one.
  // A round that quarantines or readmits a few consistent loops starts at an
  // optimum, so a Gauss-Newton step or two reaches the new one (M3500 1000:
  // 1.4e-4 m RMSE to the clean optimum; uncapped, 1e-5 m for 1-2 more).
  int update_max_iterations = 2;
  // kIncremental. Default 0 = off. Iteration cap of a preview solve before
  // the first final one: rejected loops are tested again at its solution
  // (two steps from the walk's estimate are close to the optimum), so the
  // converged solve already holds them. Measured on M3500 1000: 2 solves / 5
  // Ceres iterations instead of 2 / 6 (random, grouped; RMSE 0 instead of
  // 1.4e-4 m), but 3 / 7 at local (its quarantine then needs a round of its
  // own); each solve costs ~3 iterations of set-up, so no faster in all.
  int preview_max_iterations = 0;
  // Default Se2OptimizerOptions{} (warm-started from the robust solution).
  Se2OptimizerOptions final_solver;
  // Default true. Stage 4's solves run on one Se2GaussNewton
  // (se2_gauss_newton.h), which keeps the symbolic factorisation between
  // them and takes Ceres' iterates for final_solver's Levenberg-Marquardt;
  // its sparse_library and num_threads do not apply, and a
  // final_solver.method of kDogleg solves on Ceres. False solves on Ceres.
  // The same iterations and chi2, poses to round-off (se2_gauss_newton.h),
  // without Ceres' per-solve set-up: bench/pose_graph_bench times the solve
  // (loopmap_gauss_newton beside loopmap), bench/robust_bench stage 4
  // (--configs incremental,incremental+ceres-final: final_ms).
  bool reuse_factorisation = true;

  absl::Status Validate() const;
};

enum class LoopStage {
  kGate = 1,            // Rejected by the pairwise gate and not readmitted.
  kRobustSolve = 2,     // Rejected at the robust solution.
  kReadmission = 3,     // Kept: passed the test at the robust solution.
  kPostSolveCheck = 4,  // Quarantined at a final solution.
  kIncremental = 5,     // Decided by the time-ordered walk (kIncremental).
};
std::string_view LoopStageName(LoopStage stage);

struct LoopVerdict {
  int edge = -1;  // Index into problem.edges.
  bool kept = false;
  LoopStage stage = LoopStage::kGate;  // Where it was decided.
  int gate_partners = 0;               // Consistent partners in the gate.
  double robust_chi2 = 0.0;            // e^T Omega e at the robust solution
                                       // (kIncremental: the walk's path chi2).
  double chi2 = 0.0;                   // ... at the final solution.
  double error_m = 0.0;                // Translation error at the final solution.
  double error_rad = 0.0;              // |heading error| at the final solution.
  std::string reason;                  // "chi2 41.2 >= 16.27 at the robust solution".
};

struct OutlierRejectionResult {
  std::vector<Pose2> poses;           // Final solution over the kept loops.
  std::vector<LoopVerdict> verdicts;  // One per loop edge, in edge order.
  std::vector<bool> keep;             // Per edge of the input problem.
  int loops = 0, kept = 0, gate_rejected = 0, robust_rejected = 0, quarantined = 0;
  int incremental_rejected = 0, incremental_resolves = 0;  // kIncremental only.
  int64_t incremental_freed_nodes = 0;  // The walk's solver work (incremental_loop_gate.h).
  // The walk's path searches, and the loops a remembered path rejected
  // without one (incremental_loop_gate.h).
  int incremental_searches = 0, incremental_nearby_path_rejected = 0;
  // kIncremental: the walk's sigma0^2 (incremental_loop_gate.h); stage 4
  // readmits only below variance_factor * incremental.accept_chi2.
  double variance_factor = 1.0;
  double final_chi2 = 0.0;  // Over odometry + kept loops.
  // kIncremental: loops readmitted at the walk's estimate, before stage 4's
  // first solve.
  int pre_solve_readmitted = 0;
  // Stage 4's solver work: solves and their Ceres iterations (deterministic).
  int final_solves = 0, final_iterations = 0;
  // Of final_solves, those that reused the previous one's symbolic
  // factorisation (reuse_factorisation).
  int final_pattern_reuses = 0;
  // kIncremental: the walk's time is gate_seconds, robust_seconds is 0.
  double gate_seconds = 0.0, robust_seconds = 0.0, final_seconds = 0.0, total_seconds = 0.0;
};

// INVALID_ARGUMENT for an invalid problem or options.
absl::StatusOr<OutlierRejectionResult> RejectOutlierLoops(
    const Se2Problem& problem, const OutlierRejectionOptions& options = {});

}  // namespace loopmap

#endif  // LOOPMAP_CORE_GRAPH_OPTIMIZER_OUTLIER_REJECTION_H_
