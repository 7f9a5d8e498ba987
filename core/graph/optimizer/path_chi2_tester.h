// PathChi2AtSolution / PathChi2Tester: the incremental loop gate's path test
// (incremental_loop_gate.h) applied at a solution, for loops the gate or a
// later check rejected: e^T (Omega^-1 + Sigma_ft)^-1 e / sigma0^2 with
// Sigma_ft the covariance of the least-uncertain path between the loop's
// nodes (path_covariance_search.h). Outlier rejection's last stage readmits
// by it.
//
// Thread-safety: PathChi2AtSolution is a pure function; a PathChi2Tester
// is not thread-safe.
#ifndef LOOPMAP_CORE_GRAPH_OPTIMIZER_PATH_CHI2_TESTER_H_
#define LOOPMAP_CORE_GRAPH_OPTIMIZER_PATH_CHI2_TESTER_H_

#include <memory>
#include <vector>

#include "absl/status/statusor.h"
#include "core/graph/optimizer/incremental_loop_gate.h"
#include "core/graph/optimizer/se2_problem.h"

namespace loopmap {

// The same path test at a solution: for each (rejected) loop in `edges`,
// e^T (Omega^-1 + Sigma_ft)^-1 e / variance_factor at `poses`, the path over
// odometry and the loops with keep[k]. A lonely true loop closing a long
// cycle has a large Sigma_ft and passes where its own information fails.
// INVALID_ARGUMENT on size mismatches or an edge that is kept.
absl::StatusOr<std::vector<double>> PathChi2AtSolution(
    const Se2Problem& problem, const std::vector<bool>& keep, const std::vector<Pose2>& poses,
    double variance_factor, const std::vector<int>& edges,
    const IncrementalLoopGateOptions& options = {});

// PathChi2AtSolution for repeated calls on one problem (outlier rejection's
// stage 4 calls it up to once per round): the per-edge covariances and the
// search's scratch are built once, not per call. `problem` must outlive it.
// Not thread-safe.
class PathChi2Tester {
 public:
  explicit PathChi2Tester(const Se2Problem& problem,
                          const IncrementalLoopGateOptions& options = {});
  ~PathChi2Tester();
  PathChi2Tester(const PathChi2Tester&) = delete;
  PathChi2Tester& operator=(const PathChi2Tester&) = delete;

  // As PathChi2AtSolution(problem, keep, poses, variance_factor, edges,
  // options).
  absl::StatusOr<std::vector<double>> Chi2(const std::vector<bool>& keep,
                                           const std::vector<Pose2>& poses, double variance_factor,
                                           const std::vector<int>& edges);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace loopmap

#endif  // LOOPMAP_CORE_GRAPH_OPTIMIZER_PATH_CHI2_TESTER_H_
