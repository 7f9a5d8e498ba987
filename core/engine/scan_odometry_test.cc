#include "core/engine/scan_odometry.h"

#include <cmath>

#include "core/appearance/laser/testing/synthetic_scans.h"
#include "gtest/gtest.h"

namespace loopmap {
namespace {

using testing::IrregularRoom;
using testing::LongCorridor;
using testing::RayCast;

LaserPoints ScanAt(const std::vector<testing::Segment>& world, const Pose2& pose, uint32_t seed) {
  const testing::SyntheticScan scan = RayCast(world, pose, 30.0, 0.01, seed);
  return ScanToPoints(scan.angle_min, scan.angle_increment, scan.ranges);
}

// The 6 %/m model's sigmas for a 0.5 m step: 3 cm, 0.03 rad.
MotionEstimate OdometryOf(const Pose2& motion, double sigma = 0.03, double theta_sigma = 0.03) {
  MotionEstimate odometry;
  odometry.T_prev_robot = motion;
  odometry.covariance =
      Eigen::Vector3d(sigma * sigma, sigma * sigma, theta_sigma * theta_sigma).asDiagonal();
  return odometry;
}

TEST(ScanOdometryTest, AScanMatchCorrectsDriftedOdometryInARoom) {
  const Pose2 a{0.0, 0.0, 0.1};
  const Pose2 b{0.45, 0.2, 0.25};
  const Pose2 truth = Between(a, b);
  // Wheel odometry 5 cm and 0.04 rad off the true motion.
  const Pose2 odometry{truth.x + 0.04, truth.y - 0.03, truth.theta + 0.04};
  const ScanOdometryResult out =
      FuseScanOdometry(ScanAt(IrregularRoom(), a, 1), ScanAt(IrregularRoom(), b, 2),
                       OdometryOf(odometry), ScanOdometryOptions{});
  ASSERT_TRUE(out.fused) << out.reason;
  const Pose2& fused = out.fused->T_prev_robot;
  // The registration's floor (3 cm, 0.01 rad) weighs it like the odometry in
  // translation (the fusion goes halfway) and 9x in heading.
  EXPECT_LT(std::hypot(fused.x - truth.x, fused.y - truth.y), 0.6 * 0.05) << out.reason;
  EXPECT_LT(std::abs(fused.theta - truth.theta), 0.2 * 0.04);
  // Surer than the odometry alone: as sure as the registration's floor
  // (3 cm, 0.01 rad) and the odometry together.
  EXPECT_LT(out.fused->covariance(0, 0), 0.6 * 0.03 * 0.03);
  EXPECT_LT(out.fused->covariance(2, 2), 0.15 * 0.03 * 0.03);
  EXPECT_NE(out.reason.find("fused"), std::string::npos);
}

TEST(ScanOdometryTest, InACorridorTheOdometryKeepsTheAxis) {
  const Pose2 a{0.0, 0.0, 0.0};
  const Pose2 b{0.5, 0.1, 0.02};
  const Pose2 truth = Between(a, b);
  const Pose2 odometry{truth.x + 0.05, truth.y + 0.04, truth.theta - 0.03};
  const ScanOdometryResult out =
      FuseScanOdometry(ScanAt(LongCorridor(), a, 3), ScanAt(LongCorridor(), b, 4),
                       OdometryOf(odometry), ScanOdometryOptions{});
  ASSERT_TRUE(out.fused) << out.reason;
  const Pose2& fused = out.fused->T_prev_robot;
  // Across the corridor and in heading the scans count ...
  EXPECT_LT(std::abs(fused.y - truth.y), 0.6 * 0.04) << out.reason;
  EXPECT_LT(std::abs(fused.theta - truth.theta), 0.2 * 0.03);
  // ... along it the odometry does, with the odometry's uncertainty.
  EXPECT_NEAR(fused.x, odometry.x, 0.01);
  EXPECT_GT(out.fused->covariance(0, 0), 0.8 * 0.03 * 0.03);
  EXPECT_LT(out.fused->covariance(1, 1), 0.6 * 0.03 * 0.03);
}

TEST(ScanOdometryTest, ARegistrationThatContradictsTheOdometryLeavesItAlone) {
  const Pose2 a{0.0, 0.0, 0.0};
  const Pose2 b{0.5, 0.0, 0.0};
  // The odometry turned 0.2 rad more than the scans say, and claims 5 mrad.
  const Pose2 odometry{0.5, 0.0, 0.2};
  const ScanOdometryResult out =
      FuseScanOdometry(ScanAt(IrregularRoom(), a, 5), ScanAt(IrregularRoom(), b, 6),
                       OdometryOf(odometry, 0.01, 0.005), ScanOdometryOptions{});
  EXPECT_FALSE(out.fused);
  EXPECT_GT(out.chi2, ScanOdometryOptions{}.max_chi2);
  EXPECT_NE(out.reason.find("contradicts"), std::string::npos) << out.reason;
}

TEST(ScanOdometryTest, OffOrUnregistrableKeepsTheOdometry) {
  const LaserPoints room = ScanAt(IrregularRoom(), {0, 0, 0}, 7);
  ScanOdometryOptions off;
  off.enabled = false;
  EXPECT_FALSE(FuseScanOdometry(room, room, OdometryOf({0.5, 0, 0}), off).fused);
  const LaserPoints few = ScanAt({{5, -0.2, 5, 0.2}}, {0, 0, 0}, 8);  // A handful of returns.
  const ScanOdometryResult out =
      FuseScanOdometry(room, few, OdometryOf({0.5, 0, 0}), ScanOdometryOptions{});
  EXPECT_FALSE(out.fused);
  EXPECT_NE(out.reason.find("odometry kept"), std::string::npos) << out.reason;
}

TEST(ScanOdometryTest, BadOptionsAreRefusedByName) {
  ScanOdometryOptions options;
  options.max_chi2 = 0;
  EXPECT_NE(options.Validate().message().find("scan_odometry.max_chi2"), std::string::npos);
}

}  // namespace
}  // namespace loopmap
