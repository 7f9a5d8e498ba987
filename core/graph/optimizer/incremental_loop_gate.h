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
// whose own chi2 e^T Omega e already passes needs no path (the fast path).
// An accepted loop that moves the estimate (own chi2 >= resolve_chi2) is
// followed by a warm least-squares re-solve over odometry up to its node plus
// every accepted loop (one ceres::Problem, residual blocks appended), so later
// loops are judged against a corrected estimate.
//
// Bursts: a loop accepted through a large Sigma_ft (own chi2 >= resolve_chi2)
// opens a probation window of `burst_window` nodes. Its re-solve is checked
// against the loops accepted before it: if any of those now fails
// quarantine_chi2, the loop and every loop accepted in its burst since are
// rejected together and the previous solution restored (a group of
// mutually consistent false loops contradicts the rest of the graph, a true
// burst does not).
//
// Guarantees: odometry is never rejected; deterministic; every loop edge gets
// a decision with its chi2. Thread-safety: pure function.
#ifndef LOOPMAP_CORE_GRAPH_OPTIMIZER_INCREMENTAL_LOOP_GATE_H_
#define LOOPMAP_CORE_GRAPH_OPTIMIZER_INCREMENTAL_LOOP_GATE_H_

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
  // Default 1.0. An accepted loop with e^T Omega e at or above this triggers
  // a re-solve (M3500's mean chi2 per edge at the optimum is 0.025, so a
  // consistent loop is far below; lower means more re-solves, more time).
  double resolve_chi2 = 1.0;
  // Default 16.27. A previously accepted loop exceeding this after a re-solve
  // convicts the burst that caused it.
  double quarantine_chi2 = 16.27;
  // Default 50 nodes. Loops accepted within this many nodes (newer end) after
  // a burst opener belong to its burst.
  int burst_window = 50;
  // Default 10. Iteration cap of each intermediate re-solve.
  int resolve_max_iterations = 10;
  // Default 200000. Cap on Dijkstra pops per tested loop; when reached before
  // the other node, the whole odometry chain's covariance is used.
  int max_search_nodes = 200000;

  absl::Status Validate() const;
};

struct IncrementalLoopDecision {
  int edge = -1;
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
};

// INVALID_ARGUMENT for an invalid problem or options.
absl::StatusOr<IncrementalLoopGateResult> GateLoopsIncrementally(
    const Se2Problem& problem, const IncrementalLoopGateOptions& options = {});

}  // namespace loopmap

#endif  // LOOPMAP_CORE_GRAPH_OPTIMIZER_INCREMENTAL_LOOP_GATE_H_
