// Robustness on Manhattan M3500 (carlone) with 10, 100 and 1000 injected
// false loops (random, local, grouped; seed 1) through RejectOutlierLoops
// (core/graph/optimizer/outlier_rejection.h, default: the time-ordered
// incremental gate). Issue 4's accuracy target, asserted in all nine
// configurations: within 1 cm RMSE of the outlier-free optimum, every
// injected loop rejected, >= 99 % of true loops kept (the test prints what it
// reaches; 1000 local needs the quarantine in sigma0^2 units,
// outlier_rejection.h). Time against the clean solve is printed, not asserted
// (speed lives in bench/robust_bench.cc, against issue 4's 2x target); stage
// 4's deterministic work is asserted: a converged solve and one capped
// update, at most 6 Ceres iterations in all.
// Label eval. Fails when the data is absent.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "client/graph_io/se2_graph_io.h"
#include "core/graph/optimizer/false_loop_injector.h"
#include "core/graph/optimizer/outlier_rejection.h"
#include "core/graph/optimizer/se2_optimizer.h"
#include "gtest/gtest.h"
#include "tests/testing/real_data.h"

namespace loopmap {
namespace {

class RobustM3500EvalTest : public ::testing::TestWithParam<FalseLoopOptions::Mode> {};

TEST_P(RobustM3500EvalTest, PipelineRecoversTheCleanOptimumAndRejectsEveryFalseLoop) {
  const absl::StatusOr<std::filesystem::path> path =
      testing::RealDataPath("pose-graphs/carlone/input_M3500_g2o.g2o");
  ASSERT_TRUE(path.ok()) << path.status();
  absl::StatusOr<Se2GraphFile> graph = ReadSe2GraphFile(path->string());
  ASSERT_TRUE(graph.ok()) << graph.status();
  absl::StatusOr<Se2OptimizerResult> clean = OptimizeSe2(graph->problem);
  ASSERT_TRUE(clean.ok());
  clean = OptimizeSe2(graph->problem);  // Second run: warm caches for the timing.
  const double clean_s = clean->summary.solve_seconds;
  for (int count : {10, 100, 1000}) {
    FalseLoopOptions inject;
    inject.mode = GetParam();
    inject.count = count;
    absl::StatusOr<InjectedProblem> injected = InjectFalseLoops(graph->problem, inject);
    ASSERT_TRUE(injected.ok());
    absl::StatusOr<OutlierRejectionResult> robust = RejectOutlierLoops(injected->problem);
    ASSERT_TRUE(robust.ok()) << robust.status();
    int false_accepted = 0;
    for (int k : injected->injected) false_accepted += robust->keep[k] ? 1 : 0;
    int true_loops = 0, true_kept = 0;
    for (size_t k = 0; k < graph->problem.edges.size(); ++k) {
      if (IsOdometryEdge(graph->problem.edges[k])) continue;
      ++true_loops;
      true_kept += robust->keep[k] ? 1 : 0;
    }
    int shown = 0;
    for (const LoopVerdict& v : robust->verdicts) {
      if (v.kept || v.edge >= static_cast<int>(graph->problem.edges.size()) || ++shown > 3)
        continue;
      const Se2Edge& e = graph->problem.edges[v.edge];
      std::printf("  true loop %d (%d -> %d) rejected at %s: %s; final chi2 %.4g, error %.3f m\n",
                  v.edge, static_cast<int>(e.from.value()), static_cast<int>(e.to.value()),
                  std::string(LoopStageName(v.stage)).c_str(), v.reason.c_str(), v.chi2, v.error_m);
    }
    const double rmse = PositionRmse(robust->poses, clean->poses);
    const double true_kept_pct = 100.0 * true_kept / true_loops;
    std::printf(
        "%-7s %4d false: accepted %d, true kept %d/%d (%.2f %%), RMSE to clean %.5f m, "
        "gate %.1f + robust %.1f + final %.1f = %.1f ms = %.2fx clean (%.1f ms); "
        "gate-rejected %d, robust-rejected %d, incremental-rejected %d, quarantined %d, "
        "re-solves %d, sigma0^2 %.4f, stage 4: %d solves, %d iterations\n",
        FalseLoopModeName(GetParam()).data(), count, false_accepted, true_kept, true_loops,
        true_kept_pct, rmse, robust->gate_seconds * 1e3, robust->robust_seconds * 1e3,
        robust->final_seconds * 1e3, robust->total_seconds * 1e3, robust->total_seconds / clean_s,
        clean_s * 1e3, robust->gate_rejected, robust->robust_rejected, robust->incremental_rejected,
        robust->quarantined, robust->incremental_resolves, robust->variance_factor,
        robust->final_solves, robust->final_iterations);
    EXPECT_GE(true_kept_pct, 99.0) << FalseLoopModeName(GetParam()) << " " << count;
    EXPECT_EQ(false_accepted, 0) << FalseLoopModeName(GetParam()) << " " << count;
    EXPECT_LT(rmse, 0.01) << FalseLoopModeName(GetParam()) << " " << count;
    // Stage 4's work: readmission before the converged solve leaves at most
    // one capped update after it.
    EXPECT_LE(robust->final_solves, 2) << FalseLoopModeName(GetParam()) << " " << count;
    EXPECT_LE(robust->final_iterations, 6) << FalseLoopModeName(GetParam()) << " " << count;
  }
}

INSTANTIATE_TEST_SUITE_P(Modes, RobustM3500EvalTest,
                         ::testing::Values(FalseLoopOptions::Mode::kRandom,
                                           FalseLoopOptions::Mode::kLocal,
                                           FalseLoopOptions::Mode::kGrouped));

}  // namespace
}  // namespace loopmap
