// GateLoopClosures: pairwise-consistency gating of loop closures before a
// solve (a windowed form of PCM, Mangelson et al. ICRA 2018; ALGORITHMS.md
// §6.3).
//
// Two loops a = (i -> k, Z_a) and b = (j -> l, Z_b) whose ends are close along
// the odometry chain (|i - j| <= window and |k - l| <= window) close a short
// cycle  Z_a^-1 * O_ij * Z_b * O_lk  that must be near the identity, where O
// are dead-reckoned odometry legs. Its error is tested as a Mahalanobis
// distance against gamma, with the covariance approximated as the sum of the
// four pieces' covariances (loops' inverse information + per-step odometry
// covariance times the leg length), rotated into no common frame: the legs
// are short, so the first-order rotation terms are dropped. A loop is kept
// when at least `min_consistent_partners` other loops agree with it.
//
// Why windowed: full PCM tests all pairs (O(L^2)) and needs a maximum clique;
// long odometry legs make every pair look consistent anyway (§6.3 pitfalls).
// Short cycles are tight, and true loops in revisits come in runs, while
// false loops (random, local) rarely have a consistent neighbour. A group of
// mutually consistent false loops along a consistent path would pass: that
// is the method's known blind spot.
//
// Measured on M3500 (carlone, client/graph_io/robust_m3500_eval_test.cc):
// this gate alone does NOT meet issue 4's robustness target. With window 10 it
// rejects ~99 % of random false loops but also ~8 % of the true loops (those
// without a partner in the window), lets consistent groups of false loops
// through, and the solve then ends metres off. It is a first stage only; a
// post-solve residual check or a clique search is still needed.
//
// Cost: O(L * partners) after bucketing loops by their `from` node.
// Guarantees: odometry edges (to == from + 1, kind kOdometry) are always
// kept; deterministic. Thread-safety: pure.
#ifndef LOOPMAP_CORE_GRAPH_OPTIMIZER_LOOP_CONSISTENCY_GATE_H_
#define LOOPMAP_CORE_GRAPH_OPTIMIZER_LOOP_CONSISTENCY_GATE_H_

#include <vector>

#include "absl/status/statusor.h"
#include "core/graph/optimizer/se2_problem.h"

namespace loopmap {

struct LoopGateOptions {
  // Default 10 nodes. Longest odometry leg in a test cycle; larger finds more
  // partners for sparse true loops but loosens the test (drift).
  int window = 10;
  // Default 16.27 = chi2_3(0.999). Mahalanobis threshold of a cycle.
  double gamma = 16.27;
  // Default 1. Consistent partners a loop needs to be kept.
  int min_consistent_partners = 1;

  absl::Status Validate() const;
};

struct LoopGateResult {
  std::vector<bool> keep;     // Per edge of the input problem.
  std::vector<int> partners;  // Consistent partners per edge (0 for odometry).
  int loops = 0, rejected = 0;
};

absl::StatusOr<LoopGateResult> GateLoopClosures(const Se2Problem& problem,
                                                const LoopGateOptions& options = {});

// The problem without the rejected edges (same nodes and poses).
Se2Problem KeepGatedEdges(const Se2Problem& problem, const LoopGateResult& gate);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_GRAPH_OPTIMIZER_LOOP_CONSISTENCY_GATE_H_
