// The incremental walk's windowed re-solves (IncrementalLoopGateOptions::
// windowed_resolves, incremental_loop_gate.h) on Manhattan M3500 with 1000
// injected false loops (random, local, grouped; seed 1): RejectOutlierLoops
// with the default options must reach the same accuracy as with every
// re-solve over the whole solved graph, for at most a tenth of the solver
// work (free nodes summed over the re-solves, deterministic; wall time is
// printed, speed is asserted only through that count). The test prints both
// runs' free nodes, verdicts, RMSE to the clean optimum and time; the walk
// skipping its last full re-solve (incremental_loop_gate.cc) is part of the
// windowed count. Accuracy is asserted as issue 4 states it (within 1 cm of
// the clean optimum, no false loop kept, >= 99 % of true loops kept). Label
// eval; fails when the data is absent.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "client/graph_io/se2_graph_io.h"
#include "core/graph/optimizer/false_loop_injector.h"
#include "core/graph/optimizer/outlier_rejection.h"
#include "core/graph/optimizer/se2_optimizer.h"
#include "gtest/gtest.h"
#include "tests/testing/real_data.h"

namespace loopmap {
namespace {

struct Outcome {
  double rmse = 0.0, true_kept_pct = 0.0, ms = 0.0;
  int false_accepted = 0;
  int64_t freed_nodes = 0;
};

Outcome Reject(const Se2Problem& original, const InjectedProblem& injected,
               const std::vector<Pose2>& clean, const OutlierRejectionOptions& options) {
  absl::StatusOr<OutlierRejectionResult> r = RejectOutlierLoops(injected.problem, options);
  EXPECT_TRUE(r.ok()) << r.status();
  if (!r.ok()) return {};
  Outcome out;
  for (int k : injected.injected) out.false_accepted += r->keep[k] ? 1 : 0;
  int true_loops = 0, true_kept = 0;
  for (size_t k = 0; k < original.edges.size(); ++k) {
    if (IsOdometryEdge(original.edges[k])) continue;
    ++true_loops;
    true_kept += r->keep[k] ? 1 : 0;
  }
  out.true_kept_pct = 100.0 * true_kept / true_loops;
  out.rmse = PositionRmse(r->poses, clean);
  out.ms = r->total_seconds * 1e3;
  out.freed_nodes = r->incremental_freed_nodes;
  return out;
}

class WindowedWalkM3500EvalTest : public ::testing::TestWithParam<FalseLoopOptions::Mode> {};

TEST_P(WindowedWalkM3500EvalTest, WindowedReSolvesMatchFullOnesForATenthOfTheWork) {
  const absl::StatusOr<std::filesystem::path> path =
      testing::RealDataPath("pose-graphs/carlone/input_M3500_g2o.g2o");
  ASSERT_TRUE(path.ok()) << path.status();
  absl::StatusOr<Se2GraphFile> graph = ReadSe2GraphFile(path->string());
  ASSERT_TRUE(graph.ok()) << graph.status();
  absl::StatusOr<Se2OptimizerResult> clean = OptimizeSe2(graph->problem);
  ASSERT_TRUE(clean.ok());
  clean = OptimizeSe2(graph->problem);  // Second run: warm caches for the printed time.
  ASSERT_TRUE(clean.ok());
  FalseLoopOptions inject;
  inject.mode = GetParam();
  inject.count = 1000;
  absl::StatusOr<InjectedProblem> injected = InjectFalseLoops(graph->problem, inject);
  ASSERT_TRUE(injected.ok());

  const Outcome windowed = Reject(graph->problem, *injected, clean->poses, {});
  OutlierRejectionOptions full_options;
  full_options.incremental.windowed_resolves = false;
  const Outcome full = Reject(graph->problem, *injected, clean->poses, full_options);
  for (const auto& [name, o] : {std::pair{"windowed", windowed}, std::pair{"full", full}}) {
    std::printf(
        "%-7s 1000 false, %-8s re-solves: accepted %d false, true kept %.2f %%, RMSE to "
        "clean %.5f m, free nodes %lld, %.1f ms (clean solve %.1f ms)\n",
        FalseLoopModeName(GetParam()).data(), name, o.false_accepted, o.true_kept_pct, o.rmse,
        static_cast<long long>(o.freed_nodes), o.ms, clean->summary.solve_seconds * 1e3);
  }
  EXPECT_LE(10 * windowed.freed_nodes, full.freed_nodes);
  EXPECT_GE(windowed.true_kept_pct, 99.0);
  EXPECT_LE(windowed.false_accepted, full.false_accepted);
  EXPECT_LT(windowed.rmse, full.rmse + 0.001);
  EXPECT_EQ(windowed.false_accepted, 0);
  EXPECT_LT(windowed.rmse, 0.01);
}

INSTANTIATE_TEST_SUITE_P(Modes, WindowedWalkM3500EvalTest,
                         ::testing::Values(FalseLoopOptions::Mode::kRandom,
                                           FalseLoopOptions::Mode::kLocal,
                                           FalseLoopOptions::Mode::kGrouped));

}  // namespace
}  // namespace loopmap
