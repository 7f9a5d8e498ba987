// IncrementalLoopGate: decides loop closures in TIME ORDER (by their newer
// node), each against the current estimate with the uncertainty the graph
// accepted so far gives to the relative pose of its two nodes.
//
// Walk: the estimate starts as chained odometry. A loop f -> t with
// measurement Z arrives when its newer node does. Its innovation is
// e = t2v(Z^-1 X_f^-1 X_t) at the current estimate, and it is tested as
//   chi2 = e^T (Omega^-1 + Sigma_ft)^-1 e  <  accept_chi2,
// where Sigma_ft is the covariance of X_f^-1 X_t: first-order propagation of
// edge covariances along the least-uncertain path between f and t over
// odometry and the loops accepted so far (Olson's Dijkstra projection; a
// path through earlier accepted loops is short when the two places are
// already tied together, the whole odometry chain when they are not). A loop
// whose own chi2 e^T Omega e already passes needs no path (the fast path);
// one that fails even with the odometry chain's covariance (the most
// uncertain path, O(1) from prefix sums) needs no search either, nor one
// that fails along a recent search's path extended by odometry to its ends
// (any path's covariance bounds the graph's from above, so failing along one
// path is failing; the members of a group of false loops, consecutive pairs
// between two places, each cost a long search before).
// The search propagates covariances as sums in world perturbations (no
// trigonometry per step; the same first-order recurrence).
//
// An accepted loop that moves the estimate (own chi2 >= resolve_chi2) is
// followed by a warm least-squares re-solve over odometry up to its node plus
// every accepted loop, so later loops are judged against a corrected
// estimate. The re-solves run on Se2GaussNewton (se2_gauss_newton.h), which
// takes Ceres' iterates without its per-solve set-up, with the same
// decisions (the walk is sensitive to where a capped solve stops, so the
// solver follows Ceres step for step). What is left of the walk's time is
// mostly the searches, grouped false loops most: many of them pass the
// chain pre-test, a remembered path rejects most of those, and each of the
// others settles a good part of the graph before the far end.
// bench/robust_bench reports the walk's resolves, searches and
// nearby_path_rejected beside its time.
//
// Most re-solves are windowed (IncrementalLoopGateOptions::
// windowed_resolves): only the nodes since the trajectory was last tied to
// the map move, because the map behind them is held by the loops already
// accepted; a full re-solve each time the solved graph doubles re-optimises
// the map and measures sigma0^2, except once it cannot double again before
// the walk ends (the caller's final solve re-optimises it all anyway, and
// that last full re-solve was a large share of the walk's time). Why: full
// re-solves of the growing graph were most of the walk's time; windowed,
// the walk frees a small fraction of the nodes with the same final verdicts
// (windowed_walk_m3500_eval_test.cc asserts at most a tenth and prints the
// counts; bench/robust_bench reports freed_nodes).
//
// Groups: the re-solve after a correcting loop is checked against the loops
// accepted before it: if one of them now fails quarantine_chi2, the loop is
// rejected and the previous solution restored. Each member of a group of
// mutually consistent false loops meets the same test on arrival (its
// partners were rejected, so it still has to move the estimate), so the
// group is rejected whole when it contradicts the graph accepted so far.
//
// Guarantees: odometry is never rejected; deterministic; every loop edge gets
// a decision with its chi2. Thread-safety: pure function.
#ifndef LOOPMAP_CORE_GRAPH_OPTIMIZER_INCREMENTAL_LOOP_GATE_H_
#define LOOPMAP_CORE_GRAPH_OPTIMIZER_INCREMENTAL_LOOP_GATE_H_

#include <cstdint>
#include <memory>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/graph/optimizer/se2_problem.h"

namespace loopmap {

struct IncrementalLoopGateOptions {
  // Default 16.27 = chi2_3(0.999): one true loop in a thousand is rejected
  // on its first test if the covariances were exact; they are conservative
  // here (path propagation over-states Sigma_ft), and rejected true loops get
  // a second chance at the final solution (outlier_rejection.h).
  double accept_chi2 = 16.27;
  // Default 16.27. An accepted loop with e^T Omega e at or above this
  // triggers a re-solve (M3500's mean chi2 per edge at the optimum is 0.025,
  // so a consistent loop is far below; lower means more re-solves, more time).
  double resolve_chi2 = 16.27;
  // Default 16.27. A previously accepted loop exceeding this after a re-solve
  // convicts the burst that caused it.
  double quarantine_chi2 = 16.27;
  // Variance factor sigma0^2: every chi2 above is divided by it. Stated
  // covariances are often conservative (M3500: mean chi2 per edge 0.025 at
  // the optimum, so the odometry chain's stated covariance makes almost any
  // loop look plausible). After each full re-solve sigma0^2 = (chi2 + k0 * prior)
  // / (dof + k0), clamped to [min_variance_factor, prior]: the graph's own
  // redundancy calibrates the test, the prior rules while there is none.
  // Default prior 0.1, k0 = 30 dof, min 0.01. The prior rules the first
  // loops, when the odometry chain alone is the path: at 1 (trusting the
  // stated covariances) early false loops on Bicocca pass and the ATE at
  // threshold 0.0 is 3.3 m; at 0.1 it is 0.97 m (0.03, M3500's measured
  // factor, rejects too many true ones: 1.78 m). Measured, not derived.
  double variance_factor_prior = 0.1;
  double variance_factor_prior_dof = 30.0;
  double min_variance_factor = 0.01;
  // Default 10. Iteration cap of each intermediate re-solve.
  int resolve_max_iterations = 10;
  // Default true. Intermediate re-solves are windowed: a correcting loop
  // frees only the nodes since the trajectory was last tied to the map (from
  // the newer node of the previously accepted loop, less
  // resolve_window_margin, but not before the loop's older end); the rest is
  // held where the last solve put it. Once the solved graph has grown by
  // full_resolve_growth since the last full re-solve, the re-solve is full,
  // and only full re-solves update sigma0^2 (a windowed estimate is not the
  // optimum, so its chi2 overstates the graph's noise: on M3500 sigma0^2
  // then sticks at the prior and the test loosens). False: every re-solve
  // is full (M3500, 1000 false loops: ~12x the free nodes, the pipeline ~4x
  // slower, the same verdict counts and RMSE within 1e-5 m).
  bool windowed_resolves = true;
  // Default 2.0. Growth of the solved graph that triggers a full re-solve;
  // O(log n) of them, costing about one full solve in all (none after the
  // first once the graph cannot grow by this factor again). Measured on
  // M3500 1000 local: 1.25 and 2.0 match the full walk, 1.5 loses one
  // lonely true loop (0.32 m): the walk is sensitive to the estimate it
  // tests against, not smoothly to this number.
  double full_resolve_growth = 2.0;
  // Default 20 nodes. How far before the last tie a windowed re-solve
  // reaches, so the correction is not forced into the last few steps. A
  // safety margin, not tuned: 0 measured the same on M3500 at growth 2.
  int resolve_window_margin = 20;
  // Default 200000. Cap on Dijkstra pops per tested loop; when reached before
  // the other node, the whole odometry chain's covariance is used.
  int max_search_nodes = 200000;

  absl::Status Validate() const;
};

struct IncrementalLoopDecision {
  int edge = -1;
  bool tested = false;  // False: not a candidate (a prefilter dropped it).
  bool accepted = false;
  bool burst_rejected = false;  // Accepted, then convicted with its burst.
  double own_chi2 = 0.0;        // e^T Omega e at the estimate when tested.
  double chi2 = 0.0;            // e^T (Omega^-1 + Sigma_ft)^-1 e (own_chi2 on the fast path).
};

struct IncrementalLoopGateResult {
  std::vector<bool> keep;                          // Per edge; odometry true.
  std::vector<Pose2> poses;                        // Estimate after the walk.
  std::vector<IncrementalLoopDecision> decisions;  // One per loop, edge order.
  int resolves = 0, searches = 0, bursts_rejected = 0;
  int chain_rejected = 0;  // Rejected by the odometry-chain pre-test (no search).
  // Rejected along a recent search's path extended to its ends (no search;
  // counted apart from chain_rejected and searches).
  int nearby_path_rejected = 0;
  int full_resolves = 0;  // Of `resolves`, those over the whole solved graph.
  // Free nodes summed over all re-solves: the walk's solver work, a
  // deterministic stand-in for its time.
  int64_t freed_nodes = 0;
  double variance_factor = 1.0;  // sigma0^2 at the end of the walk.
};

// Only loops with (*candidates)[k] are walked when `candidates` is given (one
// entry per edge); the others are rejected untested. INVALID_ARGUMENT for an
// invalid problem, options or candidates size.
absl::StatusOr<IncrementalLoopGateResult> GateLoopsIncrementally(
    const Se2Problem& problem, const IncrementalLoopGateOptions& options = {},
    const std::vector<bool>* candidates = nullptr);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_GRAPH_OPTIMIZER_INCREMENTAL_LOOP_GATE_H_
