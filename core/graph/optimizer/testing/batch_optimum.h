// Test-only: the converged batch optimum a test compares an incremental or
// streamed estimate against. Se2OptimizerOptions' defaults (function
// tolerance 1e-8) stop ~1e-6 m short of the optimum; these do not.
#ifndef LOOPMAP_CORE_GRAPH_OPTIMIZER_TESTING_BATCH_OPTIMUM_H_
#define LOOPMAP_CORE_GRAPH_OPTIMIZER_TESTING_BATCH_OPTIMUM_H_

#include <utility>
#include <vector>

#include "core/graph/optimizer/se2_optimizer.h"
#include "core/graph/optimizer/se2_problem.h"
#include "gtest/gtest.h"

namespace loopmap::testing {

// Tolerances tight enough for the solve to end at the optimum, from the
// problem's own poses.
inline Se2OptimizerOptions TightOptimizerOptions() {
  Se2OptimizerOptions tight;
  tight.initialization = Se2Initialization::kFromProblem;
  tight.function_tolerance = 1e-15;
  tight.parameter_tolerance = 1e-14;
  return tight;
}

// The converged batch solve of an engine graph with `fixed` held (each
// robot's first node, as the batch backend holds them).
inline std::vector<Pose2> BatchOptimum(const PoseGraph& graph,
                                       std::vector<NodeId> fixed = {NodeId(0)}) {
  Se2Problem problem = Se2ProblemFromPoseGraph(graph);
  problem.fixed = std::move(fixed);
  absl::StatusOr<Se2OptimizerResult> result = OptimizeSe2(problem, TightOptimizerOptions());
  EXPECT_TRUE(result.ok()) << result.status();
  return result.ok() ? result->poses : std::vector<Pose2>{};
}

}  // namespace loopmap::testing

#endif  // LOOPMAP_CORE_GRAPH_OPTIMIZER_TESTING_BATCH_OPTIMUM_H_
