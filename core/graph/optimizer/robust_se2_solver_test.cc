#include "core/graph/optimizer/robust_se2_solver.h"

#include <cmath>

#include "core/graph/optimizer/robust_test_graph.h"
#include "gtest/gtest.h"

namespace loopmap {
namespace {

double MaxPositionError(const std::vector<Pose2>& a, const std::vector<Pose2>& b) {
  double worst = 0;
  for (size_t k = 0; k < a.size(); ++k) worst = std::max(worst, Distance(a[k], b[k]));
  return worst;
}

// Two laps with every true loop plus three false loops claiming that a node
// on the first lap's bottom side coincides with one on the top side.
RobustTestGraph GraphWithFalseLoops() {
  RobustTestGraph g = MakeTwoLapSquare();
  for (int k : {3, 5, 7}) g.problem.edges.push_back(RobustTestEdge(k, 27 - k, {}, 100.0, 1000.0));
  return g;
}

TEST(RobustSe2SolverTest, LeastSquaresIsPulledByFalseLoopsWhileDcsAndGncStayOnTheTruth) {
  const RobustTestGraph g = GraphWithFalseLoops();
  RobustSolveOptions ls;
  ls.kernel = RobustKernel::kNone;
  absl::StatusOr<RobustSolveResult> plain = SolveSe2Robust(g.problem, ls);
  ASSERT_TRUE(plain.ok()) << plain.status();
  EXPECT_GT(MaxPositionError(plain->poses, g.truth), 1.0);
  RobustTestGraph clean = MakeTwoLapSquare();
  absl::StatusOr<RobustSolveResult> optimum = SolveSe2Robust(clean.problem, ls);
  ASSERT_TRUE(optimum.ok());

  for (RobustKernel kernel : {RobustKernel::kDcs, RobustKernel::kGncTls}) {
    RobustSolveOptions options;
    options.kernel = kernel;
    options.kernel_width = kernel == RobustKernel::kGncTls ? 11.34 : 1.0;
    // The spanning tree would route through the false loops; DCS and GNC are
    // local methods and need a guess that does not (here: odometry, 1 cm/step).
    options.solver.initialization = Se2Initialization::kOdometry;
    absl::StatusOr<RobustSolveResult> robust = SolveSe2Robust(g.problem, options);
    ASSERT_TRUE(robust.ok()) << robust.status();
    // Within 1 mm of the optimum without the false loops (DCS keeps a tiny
    // pull s^2 chi2 ~ 4 / chi2 from each of them).
    EXPECT_LT(MaxPositionError(robust->poses, optimum->poses), 1e-3) << RobustKernelName(kernel);
    const size_t n = g.problem.edges.size();
    for (size_t k = n - 3; k < n; ++k) {
      EXPECT_LT(robust->weights[k], 0.01) << RobustKernelName(kernel) << " edge " << k;
    }
    EXPECT_EQ(robust->weights[0], 1.0);  // Odometry is never kernelled.
    EXPECT_GT(robust->weights[n - 4], 0.99) << RobustKernelName(kernel);  // A true loop.
  }
}

TEST(RobustSe2SolverTest, KernelsLeaveAnOdometryOnlyChainUntouched) {
  RobustTestGraph g = MakeTwoLapSquare();
  std::erase_if(g.problem.edges, [](const Se2Edge& e) { return !IsOdometryEdge(e); });
  RobustSolveOptions ls;
  ls.kernel = RobustKernel::kNone;
  absl::StatusOr<RobustSolveResult> plain = SolveSe2Robust(g.problem, ls);
  ASSERT_TRUE(plain.ok());
  for (RobustKernel kernel :
       {RobustKernel::kHuber, RobustKernel::kCauchy, RobustKernel::kDcs, RobustKernel::kGncTls}) {
    RobustSolveOptions options;
    options.kernel = kernel;
    options.kernel_width = 1e-6;  // Would flatten any kernelled edge.
    absl::StatusOr<RobustSolveResult> robust = SolveSe2Robust(g.problem, options);
    ASSERT_TRUE(robust.ok());
    EXPECT_LT(MaxPositionError(robust->poses, plain->poses), 1e-9) << RobustKernelName(kernel);
  }
}

TEST(RobustSe2SolverTest, HuberAndCauchyBendOnlyPastTheWidth) {
  const RobustTestGraph g = GraphWithFalseLoops();
  for (RobustKernel kernel : {RobustKernel::kHuber, RobustKernel::kCauchy}) {
    RobustSolveOptions options;
    options.kernel = kernel;
    absl::StatusOr<RobustSolveResult> robust = SolveSe2Robust(g.problem, options);
    ASSERT_TRUE(robust.ok());
    const size_t n = g.problem.edges.size();
    EXPECT_LT(robust->weights[n - 1], 0.5) << RobustKernelName(kernel);  // A false loop.
  }
}

TEST(RobustSe2SolverTest, WarmStartOfTheWrongSizeIsInvalid) {
  const RobustTestGraph g = MakeTwoLapSquare();
  const std::vector<Pose2> wrong(3);
  EXPECT_EQ(SolveSe2Robust(g.problem, {}, &wrong).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(RobustSe2SolverTest, OptionsRejectANonPositiveWidthAndKernelNamesRoundTrip) {
  RobustSolveOptions options;
  options.kernel_width = 0.0;
  EXPECT_EQ(options.Validate().code(), absl::StatusCode::kInvalidArgument);
  options.kernel_width = 1.0;
  options.gnc_mu_factor = 1.0;
  EXPECT_EQ(options.Validate().code(), absl::StatusCode::kInvalidArgument);
  for (RobustKernel k : {RobustKernel::kNone, RobustKernel::kHuber, RobustKernel::kCauchy,
                         RobustKernel::kDcs, RobustKernel::kGncTls}) {
    absl::StatusOr<RobustKernel> parsed = ParseRobustKernel(RobustKernelName(k));
    ASSERT_TRUE(parsed.ok());
    EXPECT_EQ(*parsed, k);
  }
  EXPECT_FALSE(ParseRobustKernel("tukey").ok());
}

}  // namespace
}  // namespace loopmap
