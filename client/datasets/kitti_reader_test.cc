#include "client/datasets/kitti_reader.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include "absl/strings/str_format.h"
#include "gtest/gtest.h"
#include "tests/testing/real_data.h"

namespace loopmap {
namespace {

// LOOPMAP_DATA/kitti, or an error naming what is missing.
absl::StatusOr<std::filesystem::path> KittiDir() { return testing::RealDataPath("kitti"); }

// A camera at (tx, ty, tz) turned by `yaw` about the camera's y (down) axis.
std::string PoseLine(double yaw, double tx, double ty, double tz) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  return absl::StrFormat("%.9e 0 %.9e %.9e 0 1 0 %.9e %.9e 0 %.9e %.9e\n", c, s, tx, ty, -s, c, tz);
}

TEST(KittiReaderTest, ProjectsCameraPosesOntoTheGroundPlane) {
  // Frame 1: 5 m forward, 2 m right, 0.5 m down; turned right by 0.3 rad
  // about the down axis, i.e. heading -0.3 in the planar (left-positive) frame.
  const std::string text = PoseLine(0, 0, 0, 0) + "\n" + PoseLine(0.3, 2, 0.5, 5);
  absl::StatusOr<KittiPoses> poses = ParseKittiPoses(text, "inline.txt");
  ASSERT_TRUE(poses.ok()) << poses.status();
  ASSERT_EQ(poses->T_world_robot.size(), 2u);
  EXPECT_EQ(poses->T_world_robot[0], (Pose2{0, 0, 0}));
  const Pose2& p = poses->T_world_robot[1];
  EXPECT_NEAR(p.x, 5.0, 1e-9);
  EXPECT_NEAR(p.y, -2.0, 1e-9);
  EXPECT_NEAR(p.theta, -0.3, 1e-9);
  EXPECT_NEAR(poses->T_world_camera[1].t[1], 0.5, 1e-12);
}

TEST(KittiReaderTest, PlanarHeadingFollowsTheCameraAxis) {
  // The camera looks along world -x_cam (left): heading +pi/2, and a point 1 m
  // ahead of it lies at planar (0, 1).
  absl::StatusOr<KittiPoses> poses =
      ParseKittiPoses(PoseLine(-std::numbers::pi / 2, 0, 0, 0), "left.txt");
  ASSERT_TRUE(poses.ok()) << poses.status();
  EXPECT_NEAR(poses->T_world_robot[0].theta, std::numbers::pi / 2, 1e-9);
  KittiPose ahead;
  ahead.t = {0, 0, 1};
  const Pose2 q = PlanarPoseOfCamera(ComposeKitti(poses->T_world_camera[0], ahead));
  EXPECT_NEAR(q.x, 0.0, 1e-9);
  EXPECT_NEAR(q.y, 1.0, 1e-9);
}

TEST(KittiReaderTest, WrongNumberCountNamesTheLine) {
  absl::StatusOr<KittiPoses> poses =
      ParseKittiPoses(PoseLine(0, 0, 0, 0) + "1 0 0 0 0 1 0 0 0 0 1\n", "short.txt");
  ASSERT_FALSE(poses.ok());
  EXPECT_EQ(poses.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(poses.status().message().find("short.txt:2: pose has 11 numbers, expected 12"),
            std::string::npos)
      << poses.status();
}

TEST(KittiReaderTest, NonNumericFieldNamesTheField) {
  absl::StatusOr<KittiPoses> poses = ParseKittiPoses("1 0 0 0 0 1 0 zz 0 0 1 0\n", "bad.txt");
  ASSERT_FALSE(poses.ok());
  EXPECT_NE(poses.status().message().find("bad.txt:1: t_y 'zz' is not a finite number"),
            std::string::npos)
      << poses.status();
  poses = ParseKittiPoses("1 0 0 0 0 1 0 0 0 0 nan 0\n", "nan.txt");
  EXPECT_NE(poses.status().message().find("nan.txt:1: R_22"), std::string::npos) << poses.status();
}

TEST(KittiReaderTest, NonOrthonormalRotationIsRejected) {
  // Scaled by 1.01: off by 2e-2 in R^T R.
  absl::StatusOr<KittiPoses> poses =
      ParseKittiPoses("1.01 0 0 0 0 1.01 0 0 0 0 1.01 0\n", "scaled.txt");
  ASSERT_FALSE(poses.ok());
  EXPECT_NE(poses.status().message().find("scaled.txt:1: R is not a rotation"), std::string::npos)
      << poses.status();
  // A reflection is orthonormal but has det -1.
  poses = ParseKittiPoses("-1 0 0 0 0 1 0 0 0 0 1 0\n", "mirror.txt");
  ASSERT_FALSE(poses.ok());
  EXPECT_NE(poses.status().message().find("det = -1"), std::string::npos) << poses.status();
}

TEST(KittiReaderTest, EmptyAndMissingFilesAreErrors) {
  EXPECT_EQ(ParseKittiPoses("\n\n", "empty.txt").status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ReadKittiPoses("/nonexistent/00.txt").status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(ReadKittiTimes("/nonexistent/t.txt").status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(ReadKittiPairs("/nonexistent/p.txt").status().code(), absl::StatusCode::kNotFound);
}

TEST(KittiReaderTest, TimesMustBeNonDecreasing) {
  absl::StatusOr<std::vector<double>> times = ParseKittiTimes("0.0\n1.0e-01\n0.2\n", "t.txt");
  ASSERT_TRUE(times.ok()) << times.status();
  EXPECT_EQ(*times, (std::vector<double>{0.0, 0.1, 0.2}));
  times = ParseKittiTimes("0.0\n0.2\n0.1\n", "t.txt");
  ASSERT_FALSE(times.ok());
  EXPECT_NE(times.status().message().find("t.txt:3: time 0.1 is before"), std::string::npos)
      << times.status();
}

TEST(KittiReaderTest, ParsesPairsAndRejectsBadLabels) {
  absl::StatusOr<std::vector<KittiPair>> pairs =
      ParseKittiPairs("003517 000563 1\n000010 002000 0\n", "p.txt");
  ASSERT_TRUE(pairs.ok()) << pairs.status();
  ASSERT_EQ(pairs->size(), 2u);
  EXPECT_EQ((*pairs)[0].frame_i, 3517);
  EXPECT_EQ((*pairs)[0].frame_j, 563);
  EXPECT_TRUE((*pairs)[0].same_place);
  EXPECT_FALSE((*pairs)[1].same_place);
  EXPECT_NE(ParseKittiPairs("1 2 3\n", "p.txt").status().message().find("p.txt:1: label '3'"),
            std::string::npos);
  EXPECT_NE(ParseKittiPairs("1 -2 1\n", "p.txt").status().message().find("p.txt:1: frame_j"),
            std::string::npos);
}

TEST(KittiReaderTest, RevisitsNeedBothDistanceAndFrameGap) {
  // 0..9 drive along x; 10 comes back 1 m from frame 2; 11 is 1 m from 10
  // but too recent.
  std::vector<Pose2> track;
  for (int i = 0; i < 10; ++i) track.push_back({10.0 * i, 0, 0});
  track.push_back({20, 1, 0});
  track.push_back({20, 2, 0});
  absl::StatusOr<std::vector<KittiRevisit>> revisits =
      FindKittiRevisits(track, {.max_distance_m = 3.0, .min_frame_gap = 5});
  ASSERT_TRUE(revisits.ok()) << revisits.status();
  ASSERT_EQ(revisits->size(), 2u);
  EXPECT_EQ((*revisits)[0].query, 10);
  EXPECT_EQ((*revisits)[0].match, 2);
  EXPECT_NEAR((*revisits)[0].distance_m, 1.0, 1e-12);
  EXPECT_EQ((*revisits)[1].query, 11);
  EXPECT_EQ((*revisits)[1].match, 2);  // Not 10 or 11's other recent neighbours.
  EXPECT_FALSE(FindKittiRevisits(track, {.max_distance_m = -1}).ok());
}

TEST(KittiReaderTest, VelodyneSitsBehindTheCamera) {
  const Pose2 T_robot_velodyne = PlanarCameraFromVelodyne(kKittiT_camera_velodyne_04_10);
  EXPECT_NEAR(T_robot_velodyne.x, -0.334, 1e-3);
  EXPECT_NEAR(T_robot_velodyne.y, 0.0048, 1e-4);
  EXPECT_NEAR(T_robot_velodyne.theta, 0.0019, 1e-4);
}

TEST(KittiRealDataTest, FrameCountsMatchTheReadme) {
  const absl::StatusOr<std::filesystem::path> kitti = KittiDir();
  ASSERT_TRUE(kitti.ok()) << kitti.status();
  const std::filesystem::path& dir = *kitti;
  for (const auto& [seq, frames] :
       std::vector<std::pair<std::string, size_t>>{{"00", 4541}, {"08", 4071}, {"06", 1101}}) {
    absl::StatusOr<KittiPoses> poses =
        ReadKittiPoses(dir / "odometry-gt-poses/poses" / (seq + ".txt"));
    ASSERT_TRUE(poses.ok()) << poses.status();
    EXPECT_EQ(poses->T_world_robot.size(), frames) << seq;
  }
  absl::StatusOr<std::vector<double>> times =
      ReadKittiTimes(dir / "odometry-gt-poses/times_00.txt");
  ASSERT_TRUE(times.ok()) << times.status();
  ASSERT_EQ(times->size(), 4541u);
  // 10 Hz: 4540 steps of ~0.1037 s.
  EXPECT_NEAR(times->back() / 4540.0, 0.1036, 0.0005) << times->back();
}

TEST(KittiRealDataTest, Seq00PositivePairsAreWithinThreeMetresInGroundTruth) {
  const absl::StatusOr<std::filesystem::path> kitti = KittiDir();
  ASSERT_TRUE(kitti.ok()) << kitti.status();
  const std::filesystem::path& dir = *kitti;
  absl::StatusOr<KittiPoses> poses = ReadKittiPoses(dir / "odometry-gt-poses/poses/00.txt");
  ASSERT_TRUE(poses.ok()) << poses.status();
  absl::StatusOr<std::vector<KittiPair>> pairs =
      ReadKittiPairs(dir / "lidar-loop-pairs-ssc/pairs/neg_1/00.txt");
  ASSERT_TRUE(pairs.ok()) << pairs.status();
  const std::vector<Pose2>& track = poses->T_world_robot;
  int positives = 0, within_3m = 0;
  double max_positive = 0, min_negative = 1e9;
  int64_t min_gap = 1 << 30;
  for (const KittiPair& pair : *pairs) {
    ASSERT_LT(pair.frame_i, static_cast<int64_t>(track.size()));
    ASSERT_LT(pair.frame_j, static_cast<int64_t>(track.size()));
    const double d = Distance(track[pair.frame_i], track[pair.frame_j]);
    if (pair.same_place) {
      ++positives;
      within_3m += d < 3.0;
      max_positive = std::max(max_positive, d);
      min_gap = std::min(min_gap, std::abs(pair.frame_i - pair.frame_j));
    } else {
      min_negative = std::min(min_negative, d);
    }
  }
  std::printf(
      "seq 00: %d positives, max planar distance %.3f m, %d within 3 m, min gap %lld, "
      "min negative distance %.2f m\n",
      positives, max_positive, within_3m, static_cast<long long>(min_gap), min_negative);
  EXPECT_EQ(positives, 7555);  // README.
  // README: positives 0.03-3.19 m apart (in 3-D), gap >= 934, negatives
  // >= 20 m. On the ground plane the positives are all < 3 m (measured max
  // 2.999 m): the lists were drawn with a planar 3 m rule.
  EXPECT_LT(max_positive, 3.0);
  EXPECT_GE(min_gap, 934);
  EXPECT_GT(min_negative, 20.0);

  // The revisit rule (3 m, gap > 50) finds a revisit for the later frame of
  // every positive pair (measured 7555 of 7555).
  absl::StatusOr<std::vector<KittiRevisit>> revisits = FindKittiRevisits(track);
  ASSERT_TRUE(revisits.ok()) << revisits.status();
  std::vector<bool> has_revisit(track.size(), false);
  for (const KittiRevisit& r : *revisits) has_revisit[r.query] = true;
  int covered = 0;
  for (const KittiPair& pair : *pairs) {
    if (pair.same_place) covered += has_revisit[std::max(pair.frame_i, pair.frame_j)];
  }
  std::printf("seq 00: %zu revisit frames; %d of %d positives have one\n", revisits->size(),
              covered, positives);
  EXPECT_EQ(covered, positives);
}

// Seq 08 drives its loops in reverse; SSC's demo pair 720 / 1500 is one.
TEST(KittiRealDataTest, Seq08Frame1500RevisitsTheReversePassNear720) {
  const absl::StatusOr<std::filesystem::path> kitti = KittiDir();
  ASSERT_TRUE(kitti.ok()) << kitti.status();
  const std::filesystem::path& dir = *kitti;
  absl::StatusOr<KittiPoses> poses = ReadKittiPoses(dir / "odometry-gt-poses/poses/08.txt");
  ASSERT_TRUE(poses.ok()) << poses.status();
  absl::StatusOr<std::vector<KittiRevisit>> revisits = FindKittiRevisits(poses->T_world_robot);
  ASSERT_TRUE(revisits.ok()) << revisits.status();
  const KittiRevisit* found = nullptr;
  for (const KittiRevisit& r : *revisits) {
    if (r.query == 1500) found = &r;
  }
  ASSERT_NE(found, nullptr);
  std::printf("seq 08: %zu revisit frames; 1500 revisits %lld at %.3f m\n", revisits->size(),
              static_cast<long long>(found->match), found->distance_m);
  // The nearest pass is frame 715 (measured 2.29 m; 720 is 3.45 m away).
  EXPECT_NEAR(static_cast<double>(found->match), 720.0, 10.0);
  EXPECT_LT(found->distance_m, 3.0);
  const double heading_change = std::abs(
      WrapAngle(poses->T_world_robot[1500].theta - poses->T_world_robot[found->match].theta));
  EXPECT_GT(heading_change, std::numbers::pi / 2);  // Reverse direction.
}

// Every SSC list against the poses: the README's positive counts, every
// positive inside the default revisit rule (planar < 3 m, gap > 50) and found
// by FindKittiRevisits, every negative far away.
TEST(KittiRealDataTest, AllSscPairListsFollowTheRevisitRule) {
  const absl::StatusOr<std::filesystem::path> kitti = KittiDir();
  ASSERT_TRUE(kitti.ok()) << kitti.status();
  const std::filesystem::path& dir = *kitti;
  const std::vector<std::pair<std::string, int>> readme_positives = {
      {"00", 7555}, {"02", 1684}, {"05", 4785}, {"06", 1578}, {"07", 1833}, {"08", 1994}};
  for (const auto& [seq, expected_positives] : readme_positives) {
    absl::StatusOr<KittiPoses> poses =
        ReadKittiPoses(dir / "odometry-gt-poses/poses" / (seq + ".txt"));
    ASSERT_TRUE(poses.ok()) << poses.status();
    const std::vector<Pose2>& track = poses->T_world_robot;
    absl::StatusOr<std::vector<KittiRevisit>> revisits = FindKittiRevisits(track);
    ASSERT_TRUE(revisits.ok()) << revisits.status();
    std::vector<bool> has_revisit(track.size(), false);
    for (const KittiRevisit& r : *revisits) has_revisit[r.query] = true;
    for (const std::string list : {"neg_1", "neg_10"}) {
      absl::StatusOr<std::vector<KittiPair>> pairs =
          ReadKittiPairs(dir / "lidar-loop-pairs-ssc/pairs" / list / (seq + ".txt"));
      ASSERT_TRUE(pairs.ok()) << pairs.status();
      int positives = 0, negatives = 0, covered = 0;
      double max_positive = 0, min_negative = 1e9;
      int64_t min_gap = 1 << 30;
      for (const KittiPair& pair : *pairs) {
        const int64_t later = std::max(pair.frame_i, pair.frame_j);
        ASSERT_LT(later, static_cast<int64_t>(track.size()));
        const double d = Distance(track[pair.frame_i], track[pair.frame_j]);
        if (pair.same_place) {
          ++positives;
          covered += has_revisit[later];
          max_positive = std::max(max_positive, d);
          min_gap = std::min(min_gap, std::abs(pair.frame_i - pair.frame_j));
        } else {
          ++negatives;
          min_negative = std::min(min_negative, d);
        }
      }
      std::printf(
          "%s/%s: %d positives (max %.4f m, min gap %lld, %d with a revisit), "
          "%d negatives (min %.2f m)\n",
          list.c_str(), seq.c_str(), positives, max_positive, static_cast<long long>(min_gap),
          covered, negatives, min_negative);
      // neg_10/00 lists 6852 positives (measured), not the README's 7555.
      if (list == "neg_1") {
        EXPECT_EQ(positives, expected_positives) << seq;
      }
      EXPECT_LT(max_positive, 3.0 + 1e-3) << list << "/" << seq;
      EXPECT_GT(min_gap, 50) << list << "/" << seq;
      EXPECT_EQ(covered, positives) << list << "/" << seq;
      EXPECT_GT(min_negative, 20.0) << list << "/" << seq;
      EXPECT_EQ(negatives, (list == "neg_1" ? 1 : 10) * positives) << list << "/" << seq;
    }
  }
}

}  // namespace
}  // namespace loopmap
