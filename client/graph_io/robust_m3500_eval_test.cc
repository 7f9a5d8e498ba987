// Robustness on Manhattan M3500 (carlone) with 10, 100 and 1000 injected
// false loops (random, local, grouped; seed 1): the windowed pairwise gate
// (core/graph/optimizer/loop_consistency_gate.h) then a least-squares solve.
// Issue 4's target: within 1 cm RMSE of the outlier-free optimum, every
// injected loop rejected, >= 99 % of true loops kept, <= 2x the clean solve.
// The gate alone does not meet that target yet (see loop_consistency_gate.h);
// this test prints every measurement and asserts only what the gate does
// guarantee today: >= 98 % of RANDOM false loops rejected. Label eval.
// Skipped when the data is absent.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "client/graph_io/se2_graph_io.h"
#include "core/graph/optimizer/false_loop_injector.h"
#include "core/graph/optimizer/loop_consistency_gate.h"
#include "core/graph/optimizer/se2_optimizer.h"
#include "gtest/gtest.h"

namespace loopmap {
namespace {

double PositionRmse(const std::vector<Pose2>& a, const std::vector<Pose2>& b) {
  double sum = 0;
  for (size_t k = 0; k < a.size(); ++k) sum += std::pow(Distance(a[k], b[k]), 2);
  return std::sqrt(sum / a.size());
}

class RobustM3500EvalTest : public ::testing::TestWithParam<FalseLoopOptions::Mode> {};

TEST_P(RobustM3500EvalTest, GateRejectsMostRandomFalseLoopsAndReportsTheGap) {
  const char* root = std::getenv("LOOPMAP_DATA");
  const std::string path =
      std::string(root ? root : "../shared/data") + "/pose-graphs/carlone/input_M3500_g2o.g2o";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " not present";
  absl::StatusOr<Se2GraphFile> graph = ReadSe2GraphFile(path);
  ASSERT_TRUE(graph.ok()) << graph.status();
  absl::StatusOr<Se2OptimizerResult> clean = OptimizeSe2(graph->problem);
  ASSERT_TRUE(clean.ok());
  const double clean_s = clean->summary.solve_seconds;
  for (int count : {10, 100, 1000}) {
    FalseLoopOptions inject;
    inject.mode = GetParam();
    inject.count = count;
    absl::StatusOr<InjectedProblem> injected = InjectFalseLoops(graph->problem, inject);
    ASSERT_TRUE(injected.ok());
    const auto start = std::chrono::steady_clock::now();
    absl::StatusOr<LoopGateResult> gate = GateLoopClosures(injected->problem);
    ASSERT_TRUE(gate.ok()) << gate.status();
    const double gate_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    absl::StatusOr<Se2OptimizerResult> robust =
        OptimizeSe2(KeepGatedEdges(injected->problem, *gate));
    ASSERT_TRUE(robust.ok());
    int false_accepted = 0;
    for (int k : injected->injected) false_accepted += gate->keep[k] ? 1 : 0;
    int true_loops = 0, true_kept = 0;
    for (size_t k = 0; k < graph->problem.edges.size(); ++k) {
      if (graph->problem.edges[k].to.value() == graph->problem.edges[k].from.value() + 1) continue;
      ++true_loops;
      true_kept += gate->keep[k] ? 1 : 0;
    }
    const double rmse = PositionRmse(robust->poses, clean->poses);
    const double total_s = gate_s + robust->summary.solve_seconds;
    std::printf(
        "mode %d, %4d false: false accepted %d, true kept %d/%d (%.2f %%), RMSE to clean "
        "optimum %.4f m, gate %.1f ms + solve %.1f ms = %.2fx clean solve (%.1f ms)\n",
        static_cast<int>(GetParam()), count, false_accepted, true_kept, true_loops,
        100.0 * true_kept / true_loops, rmse, gate_s * 1e3, robust->summary.solve_seconds * 1e3,
        total_s / clean_s, clean_s * 1e3);
    if (GetParam() == FalseLoopOptions::Mode::kRandom) {
      EXPECT_LE(false_accepted, std::max(1, count / 50)) << count;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Modes, RobustM3500EvalTest,
                         ::testing::Values(FalseLoopOptions::Mode::kRandom,
                                           FalseLoopOptions::Mode::kLocal,
                                           FalseLoopOptions::Mode::kGrouped));

}  // namespace
}  // namespace loopmap
