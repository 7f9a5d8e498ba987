#include "core/graph/variance_model.h"

#include "gtest/gtest.h"

namespace loopmap {
namespace {

TEST(VarianceModelTest, FirstNodeHasZeroVariance) { EXPECT_EQ(kFirstNodeVariance, 0.0); }

TEST(VarianceModelTest, EachNodeAddsSixPercentOfDistanceTravelled) {
  const VarianceModelOptions options;
  double v = kFirstNodeVariance;
  // Ten 1 m steps, then one 2.5 m step: 10 * 0.06 + 2.5 * 0.06 = 0.75.
  for (int i = 0; i < 10; ++i) v = NextNodeVariance(v, 1.0, options);
  EXPECT_NEAR(v, 0.6, 1e-12);
  v = NextNodeVariance(v, 2.5, options);
  EXPECT_NEAR(v, 0.75, 1e-12);
}

TEST(VarianceModelTest, NegativeDistanceCountsAsTravelled) {
  const VarianceModelOptions options;
  EXPECT_NEAR(NextNodeVariance(0.1, -2.0, options), 0.22, 1e-12);
}

TEST(VarianceModelTest, StandingStillKeepsVariance) {
  EXPECT_EQ(NextNodeVariance(0.3, 0.0, VarianceModelOptions{}), 0.3);
}

TEST(VarianceModelTest, OdometryEdgeVarianceGrowsWithLengthAndIsFloored) {
  VarianceModelOptions options;
  EXPECT_NEAR(OdometryEdgeVariance(2.0, options), 0.12, 1e-12);
  EXPECT_NEAR(OdometryEdgeVariance(-2.0, options), 0.12, 1e-12);
  EXPECT_EQ(OdometryEdgeVariance(0.0, options), options.min_edge_variance);
  EXPECT_GT(OdometryEdgeVariance(1e-9, options), 0.0);
  options.growth_per_metre = 0.1;
  EXPECT_NEAR(OdometryEdgeVariance(3.0, options), 0.3, 1e-12);
}

TEST(VarianceModelTest, ValidateRejectsBadOptions) {
  EXPECT_TRUE(VarianceModelOptions{}.Validate().ok());
  VarianceModelOptions negative_growth;
  negative_growth.growth_per_metre = -0.01;
  EXPECT_EQ(negative_growth.Validate().code(), absl::StatusCode::kInvalidArgument);
  VarianceModelOptions zero_floor;
  zero_floor.min_edge_variance = 0.0;
  EXPECT_EQ(zero_floor.Validate().code(), absl::StatusCode::kInvalidArgument);
  VarianceModelOptions nan_growth;
  nan_growth.growth_per_metre = std::nan("");
  EXPECT_FALSE(nan_growth.Validate().ok());
}

}  // namespace
}  // namespace loopmap
