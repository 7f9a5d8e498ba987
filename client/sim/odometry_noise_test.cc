#include "client/sim/odometry_noise.h"

#include <cmath>

#include "gtest/gtest.h"

namespace loopmap::sim {
namespace {

// Drives a 1 m radius circle in 1 cm steps; returns the final odometry pose.
Pose2 DriveCircle(const OdometryNoiseOptions& options, uint64_t seed, double step) {
  OdometryNoise noise(options, seed);
  const Pose2 T_prev_cur{std::sin(step), 1.0 - std::cos(step), step};
  Pose2 T_odom_robot;
  for (int i = 0; i < static_cast<int>(2 * 3.14159 / step); ++i) {
    T_odom_robot = Compose(T_odom_robot, noise.Corrupt(T_prev_cur));
  }
  return T_odom_robot;
}

TEST(OdometryNoiseTest, ZeroMagnitudesAreExact) {
  OdometryNoise noise(OdometryNoiseOptions::ForDriftFraction(0.0), 9);
  const Pose2 step{0.05, 0.001, 0.02};
  EXPECT_EQ(noise.Corrupt(step), step);
  EXPECT_EQ(noise.translation_scale(), 1.0);
}

TEST(OdometryNoiseTest, SameSeedRepeatsAndDifferentSeedsDiffer) {
  const OdometryNoiseOptions options = OdometryNoiseOptions::ForDriftFraction(0.055);
  const Pose2 a = DriveCircle(options, 1, 0.01), b = DriveCircle(options, 1, 0.01);
  const Pose2 c = DriveCircle(options, 2, 0.01);
  EXPECT_EQ(a, b);
  EXPECT_GT(Distance(a, c), 1e-3);
}

TEST(OdometryNoiseTest, SystematicErrorsHaveTheNominalSizeWithRandomSign) {
  const OdometryNoiseOptions options = OdometryNoiseOptions::ForDriftFraction(0.055);
  int positive = 0;
  for (uint64_t seed = 0; seed < 40; ++seed) {
    OdometryNoise noise(options, seed);
    const double bias = noise.heading_bias_per_m();
    EXPECT_GE(std::abs(bias), 0.7 * options.heading_bias - 1e-12);
    EXPECT_LE(std::abs(bias), 1.3 * options.heading_bias + 1e-12);
    EXPECT_LE(std::abs(noise.rotation_scale() - 1.0), 1.3 * options.rotation_scale_error + 1e-12);
    positive += bias > 0;
  }
  EXPECT_GT(positive, 5);
  EXPECT_LT(positive, 35);
}

TEST(OdometryNoiseOptionsTest, ScalesLinearlyWithDriftAndValidates) {
  const OdometryNoiseOptions a = OdometryNoiseOptions::ForDriftFraction(0.055);
  const OdometryNoiseOptions b = OdometryNoiseOptions::ForDriftFraction(0.11);
  EXPECT_DOUBLE_EQ(b.heading_bias, 2 * a.heading_bias);
  EXPECT_DOUBLE_EQ(b.translation_noise, 2 * a.translation_noise);
  EXPECT_TRUE(a.Validate().ok());
  OdometryNoiseOptions bad = a;
  bad.heading_noise = -1;
  EXPECT_FALSE(bad.Validate().ok());
  bad = a;
  bad.translation_scale_error = 0.5;
  EXPECT_FALSE(bad.Validate().ok());
}

}  // namespace
}  // namespace loopmap::sim
