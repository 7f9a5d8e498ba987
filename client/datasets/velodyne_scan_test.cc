#include "client/datasets/velodyne_scan.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <numbers>
#include <string>
#include <vector>

#include "client/datasets/kitti_reader.h"
#include "core/appearance/laser/scan_context.h"
#include "core/verification/laser/icp2d.h"
#include "gtest/gtest.h"
#include "tests/testing/real_data.h"

namespace loopmap {
namespace {

std::string Bytes(const std::vector<VelodynePoint>& points) {
  return std::string(reinterpret_cast<const char*>(points.data()),
                     points.size() * sizeof(VelodynePoint));
}

TEST(VelodyneScanTest, DecodesPackedFloatRecords) {
  const std::vector<VelodynePoint> in = {{1, 2, 3, 0.5f}, {-4, 5.5f, -6, 0}};
  absl::StatusOr<std::vector<VelodynePoint>> out = ParseVelodyneBin(Bytes(in), "x.bin");
  ASSERT_TRUE(out.ok()) << out.status();
  ASSERT_EQ(out->size(), 2u);
  EXPECT_EQ((*out)[1].y, 5.5f);
  EXPECT_EQ((*out)[0].reflectance, 0.5f);
}

TEST(VelodyneScanTest, TruncatedAndNonFiniteFilesAreRejected) {
  std::string bytes = Bytes({{1, 2, 3, 0}});
  absl::StatusOr<std::vector<VelodynePoint>> out = ParseVelodyneBin(bytes + "abc", "cut.bin");
  ASSERT_FALSE(out.ok());
  EXPECT_NE(out.status().message().find("cut.bin: 19 bytes is not a multiple of 16"),
            std::string::npos)
      << out.status();
  out = ParseVelodyneBin(Bytes({{1, 2, 3, 0}, {1, std::nanf(""), 0, 0}}), "nan.bin");
  ASSERT_FALSE(out.ok());
  EXPECT_NE(out.status().message().find("nan.bin: point 1"), std::string::npos) << out.status();
  EXPECT_EQ(ReadVelodyneBin("/nonexistent/0.bin").status().code(), absl::StatusCode::kNotFound);
}

TEST(VelodyneScanTest, KeepsTheNearestReturnPerBeamInsideTheHeightBand) {
  const std::vector<VelodynePoint> points = {
      {10, 0, 0, 0},      // Ahead: beam 4 of 8 (bearing 0).
      {6, 0, 0.5f, 0},    // Nearer on the same beam: kept.
      {4, 0, -1.7f, 0},   // The road: below the band.
      {0, 5, 0, 0},       // Left: beam 6 (bearing pi/2).
      {-7, 0.01f, 0, 0},  // Behind, bearing just under +pi: wraps to beam 0 (-pi).
      {1, 1, 0, 0},       // Within min_range (the car itself).
      {0, -90, 0, 0},     // Beyond max_range.
  };
  PlanarScanOptions options;
  options.num_beams = 8;
  absl::StatusOr<LaserScan> scan = VelodyneToPlanarScan(points, options);
  ASSERT_TRUE(scan.ok()) << scan.status();
  EXPECT_DOUBLE_EQ(scan->angle_min, -std::numbers::pi);
  EXPECT_DOUBLE_EQ(scan->angle_increment, std::numbers::pi / 4);
  ASSERT_EQ(scan->ranges.size(), 8u);
  EXPECT_FLOAT_EQ(scan->ranges[4], 6.f);
  EXPECT_FLOAT_EQ(scan->ranges[6], 5.f);
  EXPECT_NEAR(scan->ranges[0], 7.f, 1e-4);
  EXPECT_EQ(scan->ranges[2], 0.f);  // Bearing -pi/2: the 90 m return is out of range.
  EXPECT_EQ(scan->ranges[5], 0.f);  // The (1, 1) point is the car.
}

TEST(VelodyneScanTest, InvalidOptionsAreRejected) {
  PlanarScanOptions options;
  options.min_height_m = 2.0;
  EXPECT_EQ(VelodyneToPlanarScan({}, options).status().code(), absl::StatusCode::kInvalidArgument);
  options = {};
  options.num_beams = 2;
  EXPECT_FALSE(options.Validate().ok());
}

// KITTI seq 08 frames 720 and 1500: the same street driven in opposite
// directions (README: 3.64 m apart). The planar scans of the two Velodyne
// clouds must register into the ground-truth relative pose of the Velodynes.
class KittiLoopPairRealDataTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const absl::StatusOr<std::filesystem::path> scans =
        testing::RealDataPath("kitti/lidar-loop-pairs-ssc/scans_seq08");
    ASSERT_TRUE(scans.ok()) << scans.status();
    const std::filesystem::path dir = scans->parent_path().parent_path();  // .../kitti
    absl::StatusOr<KittiPoses> poses = ReadKittiPoses(dir / "odometry-gt-poses/poses/08.txt");
    ASSERT_TRUE(poses.ok()) << poses.status();
    ASSERT_EQ(poses->T_world_robot.size(), 4071u);
    const KittiPose& a = poses->T_world_camera[720];
    const KittiPose& b = poses->T_world_camera[1500];
    camera_distance_3d_m_ = std::hypot(a.t[0] - b.t[0], a.t[1] - b.t[1], a.t[2] - b.t[2]);
    camera_distance_m_ = Distance(poses->T_world_robot[720], poses->T_world_robot[1500]);
    T_720_1500_camera_ = Between(poses->T_world_robot[720], poses->T_world_robot[1500]);
    // Ground truth between the Velodynes, not the cameras: with the two
    // headings opposed, the 0.33 m lever arm moves the answer by ~0.67 m.
    const Pose2 T_robot_velodyne = PlanarCameraFromVelodyne(kKittiT_camera_velodyne_04_10);
    T_720_1500_truth_ = Between(Compose(poses->T_world_robot[720], T_robot_velodyne),
                                Compose(poses->T_world_robot[1500], T_robot_velodyne));
    for (const char* frame : {"000720", "001500"}) {
      absl::StatusOr<std::vector<VelodynePoint>> cloud =
          ReadVelodyneBin(dir / "lidar-loop-pairs-ssc/scans_seq08" / (std::string(frame) + ".bin"));
      ASSERT_TRUE(cloud.ok()) << cloud.status();
      clouds_.push_back(std::move(*cloud));
      absl::StatusOr<LaserScan> scan = VelodyneToPlanarScan(clouds_.back());
      ASSERT_TRUE(scan.ok()) << scan.status();
      scans_.push_back(std::move(*scan));
    }
  }

  double camera_distance_3d_m_ = 0;
  double camera_distance_m_ = 0;  // Planar.
  Pose2 T_720_1500_camera_;       // Planar, between the cameras.
  Pose2 T_720_1500_truth_;        // Planar, between the Velodynes.
  std::vector<std::vector<VelodynePoint>> clouds_;
  std::vector<LaserScan> scans_;  // 720, 1500.
};

TEST_F(KittiLoopPairRealDataTest, GroundTruthIsAReverseDirectionRevisit) {
  // README: 3.64 m apart (in 3-D); the road climbs 1.14 m between the two
  // passes, so on the ground plane they are 3.45 m apart.
  EXPECT_NEAR(camera_distance_3d_m_, 3.64, 0.01);
  EXPECT_NEAR(camera_distance_m_, 3.45, 0.01);
  EXPECT_EQ(clouds_[0].size(), 126661u);  // README.
  EXPECT_EQ(clouds_[1].size(), 126458u);
  std::printf("GT T_velo720_velo1500: x %.3f y %.3f theta %.4f (|t| %.3f m)\n", T_720_1500_truth_.x,
              T_720_1500_truth_.y, T_720_1500_truth_.theta,
              std::hypot(T_720_1500_truth_.x, T_720_1500_truth_.y));
  // Opposite directions, though not exactly: 148 degrees apart.
  EXPECT_NEAR(T_720_1500_truth_.theta, -2.591, 0.001);
  EXPECT_NEAR(T_720_1500_truth_.x, -2.036, 0.001);
  EXPECT_NEAR(T_720_1500_truth_.y, -2.043, 0.001);
}

TEST_F(KittiLoopPairRealDataTest, ScanContextAndPlicpRecoverTheGroundTruthPoseWithinHalfAMetre) {
  int returns[2] = {0, 0};
  for (int k = 0; k < 2; ++k) {
    for (float r : scans_[k].ranges) returns[k] += r > 0.f;
  }
  std::printf("planar scans: %d and %d of %zu beams have a return\n", returns[0], returns[1],
              scans_[0].ranges.size());

  // Scan Context over the outdoor range (the indoor default is 20 m).
  ScanContextOptions sc_options;
  sc_options.max_range_m = 50.0;
  absl::StatusOr<ScanContext> sc_720 =
      MakeScanContext(scans_[0].angle_min, scans_[0].angle_increment, scans_[0].ranges, sc_options);
  absl::StatusOr<ScanContext> sc_1500 =
      MakeScanContext(scans_[1].angle_min, scans_[1].angle_increment, scans_[1].ranges, sc_options);
  ASSERT_TRUE(sc_720.ok() && sc_1500.ok());
  const ScanContextMatch match =
      MatchScanContexts(*sc_1500, *sc_720, sc_options.min_common_fraction);
  const int opposite = (match.shift + sc_options.num_sectors / 2) % sc_options.num_sectors;
  const double opposite_distance =
      ScanContextShiftDistance(*sc_1500, *sc_720, opposite, sc_options.min_common_fraction);
  std::printf("scan context: distance %.3f (%.3f at the opposite shift), yaw %.4f (truth %.4f)\n",
              match.distance, opposite_distance, match.yaw_candidate_query_rad,
              T_720_1500_truth_.theta);
  // The yaw within one 6-degree sector of the truth (measured -2.618 vs
  // -2.591), and a clear minimum (measured 0.095).
  EXPECT_LT(std::abs(WrapAngle(match.yaw_candidate_query_rad - T_720_1500_truth_.theta)),
            2 * std::numbers::pi / sc_options.num_sectors);
  EXPECT_LT(match.distance, 0.5 * opposite_distance);

  const LaserPoints reference =
      ScanToPoints(scans_[0].angle_min, scans_[0].angle_increment, scans_[0].ranges, 50.0);
  const LaserPoints sensor =
      ScanToPoints(scans_[1].angle_min, scans_[1].angle_increment, scans_[1].ranges, 50.0);
  // A KITTI revisit is up to 3 m off (KittiRevisitOptions), an indoor one
  // < 1 m: Scan Context gives no translation, so allow corrections to 4 m.
  Icp2dOptions icp_options;
  icp_options.max_linear_correction_m = 4.0;
  const Icp2dResult icp =
      RegisterScans(reference, sensor, {0, 0, match.yaw_candidate_query_rad}, icp_options);
  const Pose2 error = Between(T_720_1500_truth_, icp.T_reference_sensor);
  const Pose2 camera_error = Between(T_720_1500_camera_, icp.T_reference_sensor);
  std::printf(
      "icp: x %.3f y %.3f theta %.4f, error vs Velodyne GT %.3f m (%.3f, %.3f) %.4f rad, "
      "vs camera GT %.3f m; %s\n",
      icp.T_reference_sensor.x, icp.T_reference_sensor.y, icp.T_reference_sensor.theta,
      std::hypot(error.x, error.y), error.x, error.y, error.theta,
      std::hypot(camera_error.x, camera_error.y), icp.reason.c_str());
  EXPECT_TRUE(icp.converged) << icp.reason;
  // Measured: 0.42 m (0.37 m along frame 720's heading) and 0.004 rad. The
  // offset is in the data, not ICP's basin: ICP started at the ground truth
  // converges to the same pose, for every height band (±0.3 to ±1 m) and beam
  // count (360-1440) tried. It is consistent with an unmodelled time offset
  // between the sweeps and the camera poses (the car drives at 5.7 and
  // 4.4 m/s in opposite directions: 0.375 m / 10.1 m/s = 37 ms), though that
  // is unverified. Ignoring the 0.33 m camera ->
  // Velodyne lever arm would give 0.99 m.
  EXPECT_LT(std::hypot(error.x, error.y), 0.5);
  EXPECT_LT(std::abs(error.theta), 0.02);
  EXPECT_GT(std::hypot(camera_error.x, camera_error.y), 0.8);
  // The indoor-tuned acceptance (overlap >= 0.8, icp2d.h) rejects it: measured
  // overlap 0.46. Outdoor acceptance thresholds are not tuned yet.
  EXPECT_FALSE(icp.accepted);
}

}  // namespace
}  // namespace loopmap
