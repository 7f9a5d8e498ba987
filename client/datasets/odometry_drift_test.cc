#include "client/datasets/odometry_drift.h"

#include <cmath>
#include <vector>

#include "gtest/gtest.h"

namespace loopmap {
namespace {

// A straight 100 m drive in 0.5 m steps.
std::vector<Pose2> Straight() {
  std::vector<Pose2> poses;
  for (int i = 0; i <= 200; ++i) poses.push_back({0.5 * i, 0.0, 0.0});
  return poses;
}

TEST(OdometryDriftTest, LevelZeroKeepsTheOdometry) {
  const std::vector<Pose2> poses = {{1, 2, 0.3}, {1.5, 2.1, 0.4}, {2, 2.5, 0.9}};
  absl::StatusOr<std::vector<Pose2>> out = DriftOdometry(poses, {.level = 0.0, .seed = 7});
  ASSERT_TRUE(out.ok());
  ASSERT_EQ(out->size(), poses.size());
  for (size_t i = 0; i < poses.size(); ++i) {
    EXPECT_EQ((*out)[i].x, poses[i].x);
    EXPECT_EQ((*out)[i].theta, poses[i].theta);
  }
}

TEST(OdometryDriftTest, ASeedGivesOneTrajectoryAndAnotherSeedAnother) {
  const auto a = DriftOdometry(Straight(), {.level = 0.05, .seed = 3});
  const auto b = DriftOdometry(Straight(), {.level = 0.05, .seed = 3});
  const auto c = DriftOdometry(Straight(), {.level = 0.05, .seed = 4});
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  EXPECT_EQ(a->front().x, 0.0);  // The first pose stays.
  EXPECT_EQ(a->back().x, b->back().x);
  EXPECT_EQ(a->back().theta, b->back().theta);
  EXPECT_NE(a->back().x, c->back().x);
  EXPECT_GT(std::hypot(a->back().x - 100.0, a->back().y), 0.1);
}

// Over many runs the spread of the distance driven is the scale bias (F) and
// that of the final heading the bias per metre times 100 m with the steps'
// noise: sqrt((F/10 * 100)^2 + 200 (F/2 * 0.5)^2) = 0.53 rad at F = 0.05.
TEST(OdometryDriftTest, ErrorsHaveTheStatedSpread) {
  const double f = 0.05;
  double scale2 = 0.0, heading2 = 0.0;
  const int runs = 400;
  for (int seed = 1; seed <= runs; ++seed) {
    const auto out = DriftOdometry(Straight(), {.level = f, .seed = static_cast<uint64_t>(seed)});
    ASSERT_TRUE(out.ok());
    double length = 0.0;
    for (size_t i = 1; i < out->size(); ++i) {
      length += std::hypot((*out)[i].x - (*out)[i - 1].x, (*out)[i].y - (*out)[i - 1].y);
    }
    scale2 += std::pow(length / 100.0 - 1.0, 2);
    heading2 += std::pow(out->back().theta, 2);
  }
  const double scale_sd = std::sqrt(scale2 / runs);
  const double heading_sd = std::sqrt(heading2 / runs);
  EXPECT_NEAR(scale_sd, f, 0.2 * f);
  EXPECT_NEAR(heading_sd, 0.53, 0.1);
}

TEST(OdometryDriftTest, ALevelOutOfRangeIsRefusedByName) {
  for (double level : {-0.01, 0.6, std::nan("")}) {
    const auto out = DriftOdometry(Straight(), {.level = level, .seed = 1});
    ASSERT_FALSE(out.ok()) << level;
    EXPECT_EQ(out.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_NE(out.status().message().find("odometry drift"), std::string::npos);
  }
}

}  // namespace
}  // namespace loopmap
