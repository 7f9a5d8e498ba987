#include "core/verification/laser/icp2d.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "Eigen/Dense"
#include "core/appearance/laser/testing/synthetic_scans.h"
#include "gtest/gtest.h"

namespace loopmap {
namespace {

using testing::IrregularRoom;
using testing::LongCorridor;
using testing::RayCast;
using testing::Segment;

LaserPoints Points(const std::vector<Segment>& world, const Pose2& T_world_sensor,
                   double sigma = 0.0, uint32_t seed = 1) {
  const testing::SyntheticScan s = RayCast(world, T_world_sensor, 30.0, sigma, seed);
  return ScanToPoints(s.angle_min, s.angle_increment, s.ranges);
}

constexpr double kDeg = std::numbers::pi / 180.0;

TEST(Icp2dTest, ScanToPointsSkipsMissingAndOutOfRangeReturns) {
  const LaserPoints p = ScanToPoints(0.0, std::numbers::pi / 2, {1.f, 0.f, 50.f, 2.f}, 40.0);
  ASSERT_EQ(p.points.size(), 2u);
  EXPECT_EQ(p.beam, (std::vector<int32_t>{0, 3}));
  EXPECT_NEAR(p.points[1].y(), -2.0, 1e-6);
}

// Noise sigma 1 cm, seed 3 and 4; guess off by (0.3 m, 0.2 m, 5 degrees).
TEST(Icp2dTest, RecoversAKnownTransformOfARoomScanToOneCentimetre) {
  const Pose2 T_world_ref{0.5, -0.5, 0.3};
  const Pose2 T_ref_sensor{0.4, -0.3, 12 * kDeg};
  const Pose2 T_world_sensor = Compose(T_world_ref, T_ref_sensor);
  const LaserPoints ref = Points(IrregularRoom(), T_world_ref, 0.01, 3);
  const LaserPoints sensor = Points(IrregularRoom(), T_world_sensor, 0.01, 4);
  const Pose2 guess{T_ref_sensor.x - 0.3, T_ref_sensor.y + 0.2, T_ref_sensor.theta - 5 * kDeg};
  const Icp2dResult r = RegisterScans(ref, sensor, guess);
  ASSERT_TRUE(r.converged) << r.reason;
  EXPECT_TRUE(r.accepted) << r.reason;
  EXPECT_NEAR(r.T_reference_sensor.x, T_ref_sensor.x, 0.01);
  EXPECT_NEAR(r.T_reference_sensor.y, T_ref_sensor.y, 0.01);
  EXPECT_NEAR(r.T_reference_sensor.theta, T_ref_sensor.theta, 0.5 * kDeg);
  EXPECT_GT(r.overlap_ratio, 0.8);
  EXPECT_LT(r.mean_residual_m, 0.02);
  // The covariance is symmetric positive definite and at least the floor.
  EXPECT_TRUE(r.covariance.isApprox(r.covariance.transpose()));
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(r.covariance);
  EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
  EXPECT_GE(r.covariance(0, 0), 1e-4);
  EXPECT_LT(r.covariance(0, 0), 1e-2);
}

TEST(Icp2dTest, NoiseFreeIdenticalScansConvergeAtTheGuess) {
  const LaserPoints ref = Points(IrregularRoom(), {0, 0, 0});
  const Icp2dResult r = RegisterScans(ref, ref, {0, 0, 0});
  ASSERT_TRUE(r.accepted) << r.reason;
  EXPECT_NEAR(r.T_reference_sensor.x, 0.0, 1e-6);
  EXPECT_NEAR(r.T_reference_sensor.theta, 0.0, 1e-6);
  EXPECT_GT(r.overlap_ratio, 0.99);
}

TEST(Icp2dTest, CovarianceIsLargerAlongACorridorThanAcrossIt) {
  const LaserPoints ref = Points(LongCorridor(), {0, 0, 0.05}, 0.01, 5);
  const LaserPoints sensor = Points(LongCorridor(), {0.5, 0.1, 0.0}, 0.01, 6);
  const Icp2dResult r = RegisterScans(ref, sensor, {0.5, 0.05, -0.03});
  ASSERT_TRUE(r.converged) << r.reason;
  // Across the axis (y) and in heading the walls fix the pose.
  EXPECT_NEAR(r.T_reference_sensor.y, 0.1 * std::cos(0.05) - 0.5 * std::sin(0.05), 0.02);
  EXPECT_GT(r.covariance(0, 0), 100.0 * r.covariance(1, 1));
  EXPECT_LT(r.information_condition, 0.01);
}

TEST(Icp2dTest, UnrelatedScansHaveLowOverlapAndAreRejected) {
  const LaserPoints room = Points(IrregularRoom(), {0, 0, 0}, 0.01, 7);
  const LaserPoints corridor = Points(LongCorridor(), {0, 0, 0.7}, 0.01, 8);
  const Icp2dResult r = RegisterScans(room, corridor, {0, 0, 0});
  EXPECT_FALSE(r.accepted);
  EXPECT_LT(r.overlap_ratio, 0.4) << r.reason;
  EXPECT_NE(r.reason.find("rejected"), std::string::npos);
}

TEST(Icp2dTest, DistantPlaceInTheSameRoomIsRejected) {
  const LaserPoints a = Points(IrregularRoom(), {-3, 4.5, -1.2}, 0.01, 9);
  const LaserPoints b = Points(IrregularRoom(), {6.5, -2, 2.0}, 0.01, 10);
  const Icp2dResult r = RegisterScans(a, b, {0, 0, 0});
  EXPECT_FALSE(r.accepted) << r.reason;
}

TEST(Icp2dTest, InvalidOptionsAreAReasonNotACrash) {
  const LaserPoints a = Points(IrregularRoom(), {0, 0, 0});
  Icp2dOptions options;
  options.final_correspondence_dist_m = 5.0;  // > initial.
  const Icp2dResult r = RegisterScans(a, a, {0, 0, 0}, options);
  EXPECT_FALSE(r.accepted);
  EXPECT_NE(r.reason.find("invalid Icp2dOptions"), std::string::npos) << r.reason;
  EXPECT_FALSE(RegisterScans(a, LaserPoints{}, {0, 0, 0}).accepted);
}

// Noise sigma 1 cm, seeds 11 and 12; the two poses 0.6 m and 20 degrees apart.
TEST(Icp2dTest, CorrectlyRegisteredScansAgreeAlongTheirBeams) {
  const Pose2 T_world_ref{0.5, -0.5, 0.3};
  const Pose2 T_ref_sensor{0.5, -0.3, 20 * kDeg};
  const LaserPoints ref = Points(IrregularRoom(), T_world_ref, 0.01, 11);
  const LaserPoints sensor = Points(IrregularRoom(), Compose(T_world_ref, T_ref_sensor), 0.01, 12);
  for (const ScanAgreement& a : {AgreementAlongBeams(ref, sensor, T_ref_sensor, 0.3),
                                 AgreementAlongBeams(sensor, ref, Inverse(T_ref_sensor), 0.3)}) {
    EXPECT_GT(a.visible, 100);
    EXPECT_GT(a.agree_ratio(), 0.8);
    EXPECT_LT(a.violation_ratio(), 0.05);
  }
}

// The same scans registered 1.2 m off: one scan's walls fall where the
// other's beams passed (the detector takes the worse of the two ways).
TEST(Icp2dTest, AWrongRegistrationSeesThroughTheOtherScansWalls) {
  const Pose2 T_world_ref{0.5, -0.5, 0.3};
  const Pose2 T_ref_sensor{0.5, -0.3, 20 * kDeg};
  const LaserPoints ref = Points(IrregularRoom(), T_world_ref, 0.01, 11);
  const LaserPoints sensor = Points(IrregularRoom(), Compose(T_world_ref, T_ref_sensor), 0.01, 12);
  const Pose2 wrong{T_ref_sensor.x + 1.2, T_ref_sensor.y, T_ref_sensor.theta};
  const double violation =
      std::max(AgreementAlongBeams(ref, sensor, wrong, 0.3).violation_ratio(),
               AgreementAlongBeams(sensor, ref, Inverse(wrong), 0.3).violation_ratio());
  EXPECT_GT(violation, 0.15);
}

TEST(Icp2dTest, AgreementOfAnEmptyScanSeesNothing) {
  const LaserPoints a = Points(IrregularRoom(), {0, 0, 0});
  EXPECT_EQ(AgreementAlongBeams(a, LaserPoints{}, {0, 0, 0}, 0.3).visible, 0);
  EXPECT_EQ(AgreementAlongBeams(LaserPoints{}, a, {0, 0, 0}, 0.3).visible, 0);
  EXPECT_EQ(AgreementAlongBeams(LaserPoints{}, a, {0, 0, 0}, 0.3).violation_ratio(), 0.0);
}

}  // namespace
}  // namespace loopmap
