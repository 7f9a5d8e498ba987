#include "core/graph/optimizer/outlier_rejection.h"

#include <cmath>

#include "core/graph/optimizer/robust_test_graph.h"
#include "gtest/gtest.h"

namespace loopmap {
namespace {

TEST(OutlierRejectionTest, FalseLoopsAreRejectedWithReasonsAndTrueOnesKept) {
  RobustTestGraph g = MakeTwoLapSquare();
  const size_t true_edges = g.problem.edges.size();
  // A lonely false loop (no partner) and a consistent pair of false loops.
  g.problem.edges.push_back(RobustTestEdge(4, 24, {}, 100.0, 1000.0));
  g.problem.edges.push_back(RobustTestEdge(52, 68, {0.5, 0, 0}, 100.0, 1000.0));
  g.problem.edges.push_back(RobustTestEdge(53, 69, {0.5, 0, 0}, 100.0, 1000.0));
  absl::StatusOr<OutlierRejectionResult> result = RejectOutlierLoops(g.problem);
  ASSERT_TRUE(result.ok()) << result.status();
  ASSERT_EQ(result->verdicts.size(), 43u);  // 40 true + 3 false loops.
  int previous = -1;
  for (const LoopVerdict& v : result->verdicts) {
    EXPECT_GT(v.edge, previous);  // Edge order.
    previous = v.edge;
    EXPECT_FALSE(v.reason.empty());
    const bool is_false = v.edge >= static_cast<int>(true_edges);
    EXPECT_EQ(v.kept, !is_false) << v.edge << ": " << v.reason;
    if (is_false) {
      EXPECT_GT(v.chi2, 100.0) << v.edge;
    }
  }
  for (size_t k = 0; k < true_edges; ++k) {
    if (IsOdometryEdge(g.problem.edges[k])) {
      EXPECT_TRUE(result->keep[k]);
    }
  }
  EXPECT_EQ(result->kept, 40);
  // The solution is the least-squares optimum of the true graph (to the
  // solver's tolerance).
  Se2Problem clean = g.problem;
  clean.edges.resize(true_edges);
  absl::StatusOr<Se2OptimizerResult> optimum = OptimizeSe2(clean);
  ASSERT_TRUE(optimum.ok());
  for (size_t k = 0; k < g.truth.size(); ++k) {
    EXPECT_LT(Distance(result->poses[k], optimum->poses[k]), 1e-4) << k;
  }
}

TEST(OutlierRejectionTest, ALoopTheGateDropsIsReadmittedWhenTheSolutionAgrees) {
  RobustTestGraph g = MakeTwoLapSquare();
  // Keep only one true loop: it has no partner, so the gate drops it.
  std::erase_if(g.problem.edges,
                [](const Se2Edge& e) { return !IsOdometryEdge(e) && e.from.value() != 60; });
  OutlierRejectionOptions options;
  options.method = OutlierRejectionOptions::Method::kGateRobust;
  absl::StatusOr<OutlierRejectionResult> result = RejectOutlierLoops(g.problem, options);
  ASSERT_TRUE(result.ok());
  ASSERT_EQ(result->verdicts.size(), 1u);
  EXPECT_TRUE(result->verdicts[0].kept) << result->verdicts[0].reason;
  EXPECT_EQ(result->verdicts[0].stage, LoopStage::kReadmission);
  EXPECT_EQ(result->verdicts[0].gate_partners, 0);
}

TEST(OutlierRejectionTest, ALoopErrorBoundQuarantinesAfterTheSolve) {
  RobustTestGraph g = MakeTwoLapSquare();
  OutlierRejectionOptions options;
  options.max_loop_error_m = 1e-9;  // Stricter than any real loop can meet.
  options.max_post_rounds = 1;
  absl::StatusOr<OutlierRejectionResult> result = RejectOutlierLoops(g.problem, options);
  ASSERT_TRUE(result.ok());
  EXPECT_GT(result->quarantined, 0);
  for (const LoopVerdict& v : result->verdicts) {
    if (v.stage == LoopStage::kPostSolveCheck) {
      EXPECT_FALSE(v.kept);
      EXPECT_NE(v.reason.find("translation error"), std::string::npos) << v.reason;
    }
  }
}

TEST(OutlierRejectionTest, ALoopFailingInTheGraphsNoiseUnitsIsQuarantined) {
  RobustTestGraph g = MakeTwoLapSquare();
  OutlierRejectionOptions options;
  options.quarantine_normalised_chi2 = 1e-12;  // Below any real loop's chi2 / sigma0^2.
  options.max_post_rounds = 1;
  absl::StatusOr<OutlierRejectionResult> result = RejectOutlierLoops(g.problem, options);
  ASSERT_TRUE(result.ok());
  EXPECT_GT(result->quarantined, 0);
  for (const LoopVerdict& v : result->verdicts) {
    if (v.stage != LoopStage::kPostSolveCheck) continue;
    EXPECT_FALSE(v.kept);
    EXPECT_NE(v.reason.find("sigma0^2"), std::string::npos) << v.reason;
  }
}

// The gate drops two lonely true loops of the square. With the preview solve
// they come back before the converged solve (at the walk's estimate or the
// preview's), so that solve is the last; without it they come back after
// the converged solve and need another. Same verdicts, same optimum.
TEST(OutlierRejectionTest, ThePreviewReadmitsBeforeTheConvergedSolve) {
  const RobustTestGraph g = MakeTwoLapSquare();
  OutlierRejectionOptions preview;
  preview.preview_max_iterations = 2;
  absl::StatusOr<OutlierRejectionResult> result = RejectOutlierLoops(g.problem, preview);
  ASSERT_TRUE(result.ok());
  EXPECT_EQ(result->kept, 40);
  EXPECT_EQ(result->pre_solve_readmitted, 2);
  EXPECT_EQ(result->final_solves, 2);  // Preview + one converged solve.
  for (const LoopVerdict& v : result->verdicts) {
    EXPECT_EQ(v.reason.find("final solution"), std::string::npos) << v.edge << ": " << v.reason;
  }
  OutlierRejectionOptions no_preview;
  no_preview.preview_max_iterations = 0;
  absl::StatusOr<OutlierRejectionResult> without = RejectOutlierLoops(g.problem, no_preview);
  ASSERT_TRUE(without.ok());
  EXPECT_EQ(without->pre_solve_readmitted, 0);
  EXPECT_EQ(without->final_solves, 2);  // Converged solve + the update after readmission.
  EXPECT_EQ(without->keep, result->keep);
  for (size_t k = 0; k < g.truth.size(); ++k) {
    EXPECT_LT(Distance(result->poses[k], without->poses[k]), 1e-6) << k;
  }
}

TEST(OutlierRejectionTest, InvalidOptionsAreInvalidArgument) {
  const RobustTestGraph g = MakeTwoLapSquare();
  OutlierRejectionOptions options;
  options.accept_chi2 = -1;
  EXPECT_EQ(RejectOutlierLoops(g.problem, options).status().code(),
            absl::StatusCode::kInvalidArgument);
  options = {};
  options.max_post_rounds = -1;
  EXPECT_EQ(options.Validate().code(), absl::StatusCode::kInvalidArgument);
  options = {};
  options.update_max_iterations = 0;
  EXPECT_EQ(options.Validate().code(), absl::StatusCode::kInvalidArgument);
  options = {};
  options.preview_max_iterations = -1;
  EXPECT_EQ(options.Validate().code(), absl::StatusCode::kInvalidArgument);
  options = {};
  options.quarantine_normalised_chi2 = 0.0;
  EXPECT_EQ(options.Validate().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace loopmap
