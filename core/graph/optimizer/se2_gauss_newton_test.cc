#include "core/graph/optimizer/se2_gauss_newton.h"

#include <cmath>
#include <vector>

#include "core/graph/optimizer/robust_se2_solver.h"
#include "core/graph/optimizer/robust_test_graph.h"
#include "core/graph/optimizer/se2_initialization.h"
#include "gtest/gtest.h"

namespace loopmap {
namespace {

std::vector<int> AllEdges(const Se2Problem& problem) {
  std::vector<int> all(problem.edges.size());
  for (size_t k = 0; k < all.size(); ++k) all[k] = static_cast<int>(k);
  return all;
}

std::vector<bool> HoldNodeZero(const Se2Problem& problem) {
  std::vector<bool> held(problem.poses.size(), false);
  held[0] = true;
  return held;
}

double MaxPositionGap(const std::vector<Pose2>& a, const std::vector<Pose2>& b) {
  double gap = 0.0;
  for (size_t k = 0; k < a.size(); ++k)
    gap = std::max(gap, std::hypot(a[k].x - b[k].x, a[k].y - b[k].y));
  return gap;
}

// The reference: SolveSe2Robust with no kernel (Ceres, Se2OptimizerOptions'
// defaults) from the same start.
RobustSolveResult Ceres(const Se2Problem& problem, const std::vector<Pose2>& start,
                        int max_iterations = 100) {
  RobustSolveOptions options;
  options.kernel = RobustKernel::kNone;
  options.solver.max_iterations = max_iterations;
  absl::StatusOr<RobustSolveResult> r = SolveSe2Robust(problem, options, &start);
  EXPECT_TRUE(r.ok()) << r.status();
  return r.ok() ? *r : RobustSolveResult{};
}

TEST(Se2GaussNewtonTest, FollowsCeresFromAGoodStart) {
  const RobustTestGraph g = MakeTwoLapSquare();
  const std::vector<Pose2> start = InitialSe2Poses(g.problem, Se2Initialization::kSpanningTree);
  const RobustSolveResult ceres = Ceres(g.problem, start);
  std::vector<Pose2> poses = start;
  Se2GaussNewton solver;
  absl::StatusOr<Se2GaussNewtonSummary> s =
      solver.Solve(g.problem.edges, AllEdges(g.problem), HoldNodeZero(g.problem), {}, &poses);
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_TRUE(s->converged);
  EXPECT_EQ(s->iterations, ceres.iterations);
  EXPECT_LT(MaxPositionGap(poses, ceres.poses), 1e-9);
  EXPECT_NEAR(s->final_chi2, ceres.final_chi2, 1e-9 * ceres.final_chi2);
  EXPECT_LT(s->final_chi2, s->initial_chi2);
  EXPECT_EQ(poses[0].x, start[0].x);  // The gauge, bit for bit.
}

// From all-zero poses the first Gauss-Newton steps raise the cost, so this
// exercises the Levenberg-Marquardt radius updates.
TEST(Se2GaussNewtonTest, FollowsCeresThroughRejectedSteps) {
  const RobustTestGraph g = MakeTwoLapSquare();
  const std::vector<Pose2> start(g.problem.poses.size(), Pose2{});
  for (int cap : {1, 3, 100}) {
    const RobustSolveResult ceres = Ceres(g.problem, start, cap);
    std::vector<Pose2> poses = start;
    Se2GaussNewtonOptions options;
    options.max_iterations = cap;
    absl::StatusOr<Se2GaussNewtonSummary> s = Se2GaussNewton().Solve(
        g.problem.edges, AllEdges(g.problem), HoldNodeZero(g.problem), options, &poses);
    ASSERT_TRUE(s.ok()) << s.status();
    EXPECT_EQ(s->iterations, ceres.iterations) << "cap " << cap;
    EXPECT_LT(MaxPositionGap(poses, ceres.poses), 1e-8) << "cap " << cap;
  }
}

TEST(Se2GaussNewtonTest, OptionsFromTheOptimisersAreItsLevenbergMarquardtSettings) {
  Se2OptimizerOptions optimizer;
  optimizer.max_iterations = 7;
  optimizer.function_tolerance = 1e-5;
  optimizer.parameter_tolerance = 1e-6;
  optimizer.gradient_tolerance = 1e-7;
  optimizer.initial_trust_region_radius = 1e4;
  const Se2GaussNewtonOptions options = Se2GaussNewtonOptions::From(optimizer);
  EXPECT_EQ(options.max_iterations, 7);
  EXPECT_EQ(options.function_tolerance, 1e-5);
  EXPECT_EQ(options.parameter_tolerance, 1e-6);
  EXPECT_EQ(options.gradient_tolerance, 1e-7);
  EXPECT_EQ(options.initial_trust_region_radius, 1e4);
  EXPECT_EQ(options.max_trust_region_radius, 1e16);
  optimizer.initial_trust_region_radius = 1e20;  // The cap never below the start.
  EXPECT_EQ(Se2GaussNewtonOptions::From(optimizer).max_trust_region_radius, 1e20);
}

TEST(Se2GaussNewtonTest, HeldNodesKeepTheirPosesAndMatchCeresWithThemFixed) {
  RobustTestGraph g = MakeTwoLapSquare();
  const std::vector<Pose2> start = InitialSe2Poses(g.problem, Se2Initialization::kSpanningTree);
  std::vector<bool> held(g.problem.poses.size(), false);
  for (int k : {0, 1, 2, 3, 4, 5}) {
    held[k] = true;
    g.problem.fixed.push_back(NodeId(k));
  }
  const RobustSolveResult ceres = Ceres(g.problem, start);
  std::vector<Pose2> poses = start;
  absl::StatusOr<Se2GaussNewtonSummary> s =
      Se2GaussNewton().Solve(g.problem.edges, AllEdges(g.problem), held, {}, &poses);
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_EQ(s->variables, static_cast<int>(g.problem.poses.size()) - 6);
  for (int k = 0; k < 6; ++k) {
    EXPECT_EQ(poses[k].x, start[k].x);
    EXPECT_EQ(poses[k].y, start[k].y);
    EXPECT_EQ(poses[k].theta, start[k].theta);
  }
  EXPECT_LT(MaxPositionGap(poses, ceres.poses), 1e-9);
}

TEST(Se2GaussNewtonTest, KeepsThePatternWhenLoopsLeaveAndRebuildsItWhenNewOnesArrive) {
  const RobustTestGraph g = MakeTwoLapSquare();
  const std::vector<Pose2> start = InitialSe2Poses(g.problem, Se2Initialization::kSpanningTree);
  const std::vector<bool> held = HoldNodeZero(g.problem);
  std::vector<int> active = AllEdges(g.problem);
  const int last_loop = active.back();
  active.pop_back();  // A loop the first pattern lacks.
  Se2GaussNewton solver;
  std::vector<Pose2> poses = start;
  absl::StatusOr<Se2GaussNewtonSummary> s = solver.Solve(g.problem.edges, active, held, {}, &poses);
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_FALSE(s->reused_pattern);
  // Fewer loops: the pattern stays, and the result is a fresh solver's.
  std::vector<int> fewer(active.begin(), active.end() - 5);
  std::vector<Pose2> reused = poses, fresh = poses;
  s = solver.Solve(g.problem.edges, fewer, held, {}, &reused);
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_TRUE(s->reused_pattern);
  ASSERT_TRUE(Se2GaussNewton().Solve(g.problem.edges, fewer, held, {}, &fresh).ok());
  EXPECT_LT(MaxPositionGap(reused, fresh), 1e-9);
  // A loop outside the pattern: rebuilt.
  fewer.push_back(last_loop);
  s = solver.Solve(g.problem.edges, fewer, held, {}, &reused);
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_FALSE(s->reused_pattern);
}

TEST(Se2GaussNewtonTest, RejectsBadInput) {
  const RobustTestGraph g = MakeTwoLapSquare();
  std::vector<Pose2> poses = g.problem.poses;
  Se2GaussNewton solver;
  const std::vector<bool> short_held(3, false);
  EXPECT_EQ(solver.Solve(g.problem.edges, {0}, short_held, {}, &poses).status().code(),
            absl::StatusCode::kInvalidArgument);
  const std::vector<int> out_of_range = {static_cast<int>(g.problem.edges.size())};
  EXPECT_EQ(solver.Solve(g.problem.edges, out_of_range, HoldNodeZero(g.problem), {}, &poses)
                .status()
                .code(),
            absl::StatusCode::kInvalidArgument);
  Se2GaussNewtonOptions bad;
  bad.max_iterations = -1;
  EXPECT_EQ(bad.Validate().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace loopmap
