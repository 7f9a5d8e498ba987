#include "client/datasets/laser_loop_eval.h"

#include <cstdlib>
#include <filesystem>
#include <string>

#include "client/datasets/carmen_reader.h"
#include "gtest/gtest.h"
#include "tests/testing/real_data.h"

namespace loopmap {
namespace {

absl::StatusOr<CarmenLog> RealLog(const std::string& name) {
  absl::StatusOr<std::filesystem::path> path =
      testing::RealDataPath("laser/carmen/" + name + "-corrected.log.gz");
  if (!path.ok()) return path.status();
  return ReadCarmenLog(*path);
}

// The fast slice: the first 300 intel scans hold the first loop around the
// lab (measured: ~60 queries with a true loop).
TEST(LaserLoopEvalTest, RealDataIntelSliceClosesLoopsWithoutFalseClosures) {
  absl::StatusOr<CarmenLog> log = RealLog("intel");
  if (absl::IsNotFound(log.status())) GTEST_FAIL() << "no data: " << log.status();
  ASSERT_TRUE(log.ok()) << log.status();
  LaserLoopEvalOptions options;
  options.max_scans = 300;
  const LaserLoopEvalReport r = EvaluateLaserLoops(*log, "intel-300", options);
  EXPECT_GT(r.queries_with_loop, 20);
  EXPECT_EQ(r.false_detections, 0);
  EXPECT_GT(r.true_detections, 0);
  EXPECT_GT(r.recall_at_5, 0.3);
  EXPECT_LT(r.translation_error_median_m, 0.1);
}

TEST(LaserLoopEvalTest, RealDataConsecutiveIntelScansRegisterWithSmallResidual) {
  absl::StatusOr<CarmenLog> log = RealLog("intel");
  if (absl::IsNotFound(log.status())) GTEST_FAIL() << "no data: " << log.status();
  ASSERT_TRUE(log.ok()) << log.status();
  // Every 9th pair of consecutive scans (they are >= 0.5 m or 0.35 rad apart:
  // the intel log is already thinned), seeded by odometry.
  int tried = 0, converged = 0, close = 0;
  for (size_t i = 1; i < log->scans.size(); i += 9) {
    const CarmenScan& a = log->scans[i - 1];
    const CarmenScan& b = log->scans[i];
    const LaserPoints pa = ScanToPoints(a.scan.angle_min, a.scan.angle_increment, a.scan.ranges);
    const LaserPoints pb = ScanToPoints(b.scan.angle_min, b.scan.angle_increment, b.scan.ranges);
    const Icp2dResult r = RegisterScans(pa, pb, Between(a.T_odom_robot, b.T_odom_robot));
    ++tried;
    if (!r.converged) continue;
    ++converged;
    EXPECT_LT(r.mean_residual_m, 0.05) << "scan " << i << ": " << r.reason;
    const Pose2 gt = Between(a.T_world_robot, b.T_world_robot);
    close += std::hypot(r.T_reference_sensor.x - gt.x, r.T_reference_sensor.y - gt.y) < 0.15 &&
             std::abs(WrapAngle(r.T_reference_sensor.theta - gt.theta)) < 0.035;
  }
  EXPECT_GE(converged, tried * 9 / 10) << converged << " of " << tried;
  EXPECT_GE(close, converged * 9 / 10) << close << " of " << converged;
}

}  // namespace
}  // namespace loopmap
