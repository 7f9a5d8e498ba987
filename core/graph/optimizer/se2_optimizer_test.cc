#include "core/graph/optimizer/se2_optimizer.h"

#include <cmath>
#include <numbers>
#include <random>

#include "gtest/gtest.h"

namespace loopmap {
namespace {

Se2Edge MakeEdge(int from, int to, Pose2 z, Eigen::Matrix3d info) {
  return {NodeId(from), NodeId(to), to == from + 1 ? EdgeKind::kOdometry : EdgeKind::kLoop, z,
          info};
}

// Two measurements of the same step, 1 m and 2 m, with weights 1 and 3: the
// optimum is the weighted mean 1.75 m with chi2 1 * 0.75^2 + 3 * 0.25^2.
TEST(Se2OptimizerTest, TwoConflictingEdgesReachTheWeightedMean) {
  Se2Problem problem;
  problem.poses = {{0, 0, 0}, {0, 0, 0}};
  problem.edges = {MakeEdge(0, 1, {1, 0, 0}, Eigen::Matrix3d::Identity()),
                   MakeEdge(0, 1, {2, 0, 0}, 3.0 * Eigen::Matrix3d::Identity())};
  absl::StatusOr<Se2OptimizerResult> result = OptimizeSe2(problem);
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_NEAR(result->poses[1].x, 1.75, 1e-9);
  EXPECT_NEAR(result->poses[1].y, 0.0, 1e-9);
  EXPECT_NEAR(result->summary.final_chi2, 0.75 * 0.75 + 3 * 0.25 * 0.25, 1e-9);
  EXPECT_EQ(result->poses[0], (Pose2{0, 0, 0}));  // The gauge did not move.
}

// A square loop with noisy odometry recovers the true square when the loop
// closure is much more certain than the odometry; and chi2 falls.
TEST(Se2OptimizerTest, SquareLoopIsClosed) {
  Se2Problem problem;
  const double h = std::numbers::pi / 2;
  problem.poses.assign(4, Pose2{});
  const Eigen::Matrix3d odo = Eigen::Vector3d(100, 100, 1000).asDiagonal();
  problem.edges = {MakeEdge(0, 1, {1.0, 0.02, h + 0.01}, odo),
                   MakeEdge(1, 2, {1.01, -0.01, h - 0.02}, odo),
                   MakeEdge(2, 3, {0.98, 0.0, h + 0.01}, odo),
                   MakeEdge(3, 0, {1.0, 0.0, h}, 1e4 * Eigen::Matrix3d::Identity())};
  for (Se2Initialization init : {Se2Initialization::kOdometry, Se2Initialization::kSpanningTree}) {
    Se2OptimizerOptions options;
    options.initialization = init;
    absl::StatusOr<Se2OptimizerResult> result = OptimizeSe2(problem, options);
    ASSERT_TRUE(result.ok());
    EXPECT_TRUE(result->summary.converged) << result->summary.message;
    EXPECT_LT(result->summary.final_chi2, 1.0);
    EXPECT_NEAR(result->poses[2].x, 1.0, 0.05);
    EXPECT_NEAR(result->poses[2].y, 1.0, 0.05);
    EXPECT_NEAR(result->poses[3].x, 0.0, 0.05);
  }
}

TEST(Se2OptimizerTest, AnisotropicInformationUsesG2oConvention) {
  // One edge with rotated measurement and anisotropic information, pulled by
  // a second edge: the optimum must make the g2o chi2 stationary, which the
  // Ceres-example residual (no R_z^T) would not. Check against a brute-force
  // minimisation of Se2Chi2 along each coordinate.
  Se2Problem problem;
  problem.poses = {{0, 0, 0}, {0, 0, 0}};
  Eigen::Matrix3d aniso;
  aniso << 100, 20, 5, 20, 10, 0, 5, 0, 50;
  problem.edges = {MakeEdge(0, 1, {1.0, 0.5, 0.8}, aniso),
                   MakeEdge(0, 1, {1.2, 0.3, 0.7}, Eigen::Vector3d(1, 30, 10).asDiagonal())};
  absl::StatusOr<Se2OptimizerResult> result = OptimizeSe2(problem);
  ASSERT_TRUE(result.ok());
  const double best = result->summary.final_chi2;
  for (int c = 0; c < 3; ++c) {
    for (double d : {-1e-4, 1e-4}) {
      std::vector<Pose2> p = result->poses;
      (c == 0 ? p[1].x : c == 1 ? p[1].y : p[1].theta) += d;
      EXPECT_GT(Se2Chi2(problem, p), best - 1e-12) << "coordinate " << c;
    }
  }
}

TEST(Se2OptimizerTest, WarmStartFromOptimumTakesNoRealStep) {
  Se2Problem problem;
  problem.poses = {{0, 0, 0}, {0, 0, 0}};
  problem.edges = {MakeEdge(0, 1, {1, 0, 0}, Eigen::Matrix3d::Identity()),
                   MakeEdge(0, 1, {2, 0, 0}, Eigen::Matrix3d::Identity())};
  absl::StatusOr<std::unique_ptr<Se2Optimizer>> optimizer =
      Se2Optimizer::Create(problem, Se2OptimizerOptions{});
  ASSERT_TRUE(optimizer.ok());
  const Se2OptimizerSummary first = (*optimizer)->Solve();
  const Se2OptimizerSummary second = (*optimizer)->Solve();
  EXPECT_NEAR(second.initial_chi2, first.final_chi2, 1e-12);
  EXPECT_NEAR(second.final_chi2, first.final_chi2, 1e-12);
  ASSERT_TRUE((*optimizer)->SetPoses({{0, 0, 0}, {5, 0, 0}}).ok());
  EXPECT_GT((*optimizer)->Chi2(), 10.0);
  EXPECT_NEAR((*optimizer)->Solve().final_chi2, first.final_chi2, 1e-9);
  EXPECT_FALSE((*optimizer)->SetPoses({{0, 0, 0}}).ok());
}

TEST(Se2OptimizerOptionsTest, ValidateNamesTheBadField) {
  Se2OptimizerOptions options;
  options.initial_trust_region_radius = -1;
  EXPECT_NE(options.Validate().message().find("initial_trust_region_radius"), std::string::npos);
  options = {};
  options.num_threads = 0;
  EXPECT_NE(options.Validate().message().find("num_threads"), std::string::npos);
  EXPECT_TRUE(Se2OptimizerOptions{}.Validate().ok());
}

TEST(Se2OptimizerTest, CreateRejectsInvalidProblem) {
  Se2Problem problem;
  problem.poses = {{0, 0, 0}};
  problem.edges = {MakeEdge(0, 2, {1, 0, 0}, Eigen::Matrix3d::Identity())};
  EXPECT_EQ(Se2Optimizer::Create(problem, {}).status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace loopmap
