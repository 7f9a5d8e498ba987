#include "client/sim/simulator.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <numbers>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "client/keyframe_log.h"
#include "gtest/gtest.h"
#include "opencv2/core.hpp"
#include "opencv2/imgcodecs.hpp"

namespace loopmap::sim {
namespace {

namespace fs = std::filesystem;

std::vector<SimKeyframe> DefaultRun(const SimOptions& options = {}) {
  absl::StatusOr<World> world = MakeWorld(options.world);
  EXPECT_TRUE(world.ok()) << world.status();
  absl::StatusOr<std::vector<SimKeyframe>> keyframes = SimulateTrajectory(options, *world);
  EXPECT_TRUE(keyframes.ok()) << keyframes.status();
  return *std::move(keyframes);
}

// Pairs (i, j), j > i + 10, whose ground-truth positions are within radius.
std::vector<std::pair<int, int>> Revisits(const std::vector<SimKeyframe>& k, double radius) {
  std::vector<std::pair<int, int>> pairs;
  for (size_t j = 0; j < k.size(); ++j) {
    for (size_t i = 0; i + 10 < j; ++i) {
      if (Distance(k[i].T_world_robot, k[j].T_world_robot) < radius) pairs.emplace_back(i, j);
    }
  }
  return pairs;
}

TEST(SimulatorTest, KeyframesAreEveryMetreFromTheOrigin) {
  const std::vector<SimKeyframe> k = DefaultRun();
  ASSERT_GE(k.size(), 60u);
  EXPECT_EQ(k[0].T_world_robot, (Pose2{0, 0, 0}));
  EXPECT_EQ(k[0].T_odom_robot, (Pose2{0, 0, 0}));
  for (size_t i = 0; i < k.size(); ++i) {
    EXPECT_EQ(k[i].seq, static_cast<int64_t>(i));
    EXPECT_DOUBLE_EQ(k[i].distance_m, static_cast<double>(i));
    EXPECT_DOUBLE_EQ(k[i].stamp, i / 0.5);
    // On straight stretches consecutive keyframes are 1 m apart; on 1 m arcs
    // the chord is a little shorter.
    if (i > 0) {
      EXPECT_NEAR(Distance(k[i - 1].T_world_robot, k[i].T_world_robot), 0.95, 0.051);
    }
  }
}

TEST(SimulatorTest, DefaultRouteDriftsTwoToTenPercentOfDistance) {
  const SimSummary s = Summarize(DefaultRun());
  std::printf(
      "default route (loop, seed 1): %d keyframes, %.1f m, final odometry error %.2f m "
      "= %.2f %% of distance, max %.2f m, heading error %.3f rad\n",
      s.keyframes, s.distance_m, s.final_odom_error_m, 100 * s.final_drift_fraction,
      s.max_odom_error_m, s.final_heading_error_rad);
  EXPECT_GE(s.final_drift_fraction, 0.02);
  EXPECT_LE(s.final_drift_fraction, 0.10);
}

TEST(SimulatorTest, DriftAcrossSeedsCentresOnTheTarget) {
  std::vector<double> drifts;
  for (uint64_t seed = 1; seed <= 20; ++seed) {
    SimOptions options;
    options.seed = seed;
    drifts.push_back(Summarize(DefaultRun(options)).final_drift_fraction);
  }
  std::sort(drifts.begin(), drifts.end());
  const double median = 0.5 * (drifts[9] + drifts[10]);
  std::printf("loop drift over seeds 1..20: min %.2f %%, median %.2f %%, max %.2f %%\n",
              100 * drifts.front(), 100 * median, 100 * drifts.back());
  EXPECT_NEAR(median, SimOptions{}.drift_fraction, 0.015);
  EXPECT_GT(drifts.front(), 0.01);
}

TEST(SimulatorTest, DifferentSeedsGiveDifferentNoiseAndSameSeedRepeats) {
  SimOptions a, b;
  b.seed = 2;
  const std::vector<SimKeyframe> ka = DefaultRun(a), ka2 = DefaultRun(a), kb = DefaultRun(b);
  ASSERT_EQ(ka.size(), kb.size());
  EXPECT_EQ(ka.back().T_odom_robot, ka2.back().T_odom_robot);
  EXPECT_EQ(ka.back().T_world_robot, kb.back().T_world_robot);
  EXPECT_GT(Distance(ka.back().T_odom_robot, kb.back().T_odom_robot), 0.5);
}

TEST(SimulatorTest, ZeroDriftOdometryIsGroundTruth) {
  SimOptions options;
  options.drift_fraction = 0.0;
  for (const SimKeyframe& k : DefaultRun(options)) {
    EXPECT_NEAR(Distance(k.T_odom_robot, k.T_world_robot), 0.0, 1e-9) << "keyframe " << k.seq;
    EXPECT_NEAR(WrapAngle(k.T_odom_robot.theta - k.T_world_robot.theta), 0.0, 1e-9);
  }
}

TEST(SimulatorTest, DefaultRouteRevisitsPlaces) {
  const std::vector<SimKeyframe> k = DefaultRun();
  const std::vector<std::pair<int, int>> pairs = Revisits(k, 1.0);
  // Count distinct later keyframes that revisit something.
  std::vector<int> revisiting;
  for (const auto& [i, j] : pairs) revisiting.push_back(j);
  revisiting.erase(std::unique(revisiting.begin(), revisiting.end()), revisiting.end());
  std::printf("%zu revisit pairs, %zu revisiting keyframes\n", pairs.size(), revisiting.size());
  EXPECT_GE(revisiting.size(), 20u);
  // Odometry alone would not close them: drift at the revisits is metres.
  double worst_odom_gap = 0.0;
  for (const auto& [i, j] : pairs) {
    worst_odom_gap = std::max(worst_odom_gap, Distance(k[i].T_odom_robot, k[j].T_odom_robot));
  }
  EXPECT_GT(worst_odom_gap, 2.0);
}

double MeanAbsDiff(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  const cv::Scalar m = cv::mean(diff);
  return (m[0] + m[1] + m[2]) / 3.0;
}

// Aligns `earlier` to `later` using the known heading difference
// (core/panorama.h: du = d_theta * W / (2 pi)) and compares.
double AlignedDifference(const Panorama& earlier, const Panorama& later, double d_theta) {
  const int w = earlier.image.cols;
  const int du = static_cast<int>(std::lround(d_theta * w / (2 * std::numbers::pi)));
  cv::Mat shifted(earlier.image.size(), earlier.image.type());
  for (int u = 0; u < w; ++u) earlier.image.col(((u - du) % w + w) % w).copyTo(shifted.col(u));
  return MeanAbsDiff(shifted, later.image);
}

TEST(SimulatorTest, RevisitedPlacesLookMoreAlikeThanPlacesFiveMetresApart) {
  const SimOptions options;
  absl::StatusOr<World> world = MakeWorld(options.world);
  ASSERT_TRUE(world.ok());
  const std::vector<SimKeyframe> k = DefaultRun(options);
  std::vector<Panorama> panoramas;
  for (const SimKeyframe& key : k) {
    panoramas.push_back(RenderPanorama(*world, key.T_world_robot, options.render));
  }
  auto difference = [&](int i, int j) {
    return AlignedDifference(panoramas[i], panoramas[j],
                             k[j].T_world_robot.theta - k[i].T_world_robot.theta);
  };
  double same = 0.0, apart = 0.0;
  int n_same = 0, n_apart = 0;
  for (const auto& [i, j] : Revisits(k, 0.5)) same += difference(i, j), ++n_same;
  for (size_t i = 0; i + 5 < k.size(); ++i) {
    if (Distance(k[i].T_world_robot, k[i + 5].T_world_robot) < 4.0) continue;  // Corners.
    apart += difference(i, i + 5), ++n_apart;
  }
  ASSERT_GT(n_same, 5);
  ASSERT_GT(n_apart, 20);
  same /= n_same;
  apart /= n_apart;
  std::printf("mean abs difference: revisits (< 0.5 m) %.1f over %d pairs, 5 m apart %.1f\n", same,
              n_same, apart);
  EXPECT_LT(same, 0.6 * apart);
}

fs::path FreshDir(const std::string& name) {
  fs::path dir =
      fs::path(::testing::TempDir()) / absl::StrCat("simulator_test_", name, "_", ::getpid());
  fs::remove_all(dir);
  return dir;
}

TEST(SimulateToKeyframeLogTest, WritesALogThatReadsBackWithGroundTruth) {
  SimOptions options;
  options.max_distance_m = 12.0;
  options.write_scans = true;
  const fs::path dir = FreshDir("log");
  int last_done = 0, calls = 0;
  absl::StatusOr<SimSummary> summary =
      SimulateToKeyframeLog(options, dir, [&](int done, int total) {
        EXPECT_EQ(done, last_done + 1);
        EXPECT_EQ(total, 13);
        last_done = done;
        ++calls;
      });
  ASSERT_TRUE(summary.ok()) << summary.status();
  EXPECT_EQ(summary->keyframes, 13);
  EXPECT_EQ(calls, 13);
  EXPECT_DOUBLE_EQ(summary->distance_m, 12.0);

  absl::StatusOr<std::vector<KeyframeLogRow>> rows = ReadKeyframeLog(dir);
  ASSERT_TRUE(rows.ok()) << rows.status();
  ASSERT_EQ(rows->size(), 13u);
  absl::StatusOr<World> world = MakeWorld(options.world);
  ASSERT_TRUE(world.ok());
  const std::vector<SimKeyframe> expected = DefaultRun(options);
  for (size_t i = 0; i < rows->size(); ++i) {
    const KeyframeLogRow& row = (*rows)[i];
    ASSERT_TRUE(row.ground_truth.has_value());
    EXPECT_EQ(*row.ground_truth, expected[i].T_world_robot);
    EXPECT_EQ(row.odom, expected[i].T_odom_robot);
    EXPECT_EQ(row.image_path, absl::StrFormat("images/%06d.png", i));
    const cv::Mat image = cv::imread((dir / row.image_path).string(), cv::IMREAD_COLOR);
    ASSERT_FALSE(image.empty()) << row.image_path;
    const Panorama panorama = RenderPanorama(*world, expected[i].T_world_robot);
    EXPECT_EQ(cv::norm(image, panorama.image, cv::NORM_INF), 0.0);  // PNG is lossless.
    absl::StatusOr<std::vector<float>> depth = ReadDepthFile(dir / row.depth_path);
    ASSERT_TRUE(depth.ok()) << depth.status();
    EXPECT_EQ(*depth, panorama.depth);
    absl::StatusOr<LaserScan> scan = ReadScanFile(dir / row.scan_path);
    ASSERT_TRUE(scan.ok()) << scan.status();
    ASSERT_EQ(scan->ranges.size(), 320u);
    // Counter-clockwise scan: ranges[0] is the last panorama column.
    EXPECT_EQ(scan->ranges.front(), panorama.depth.back());
    EXPECT_NEAR(scan->angle_min, -std::numbers::pi + std::numbers::pi / 320, 1e-12);
  }
}

TEST(SimulateToKeyframeLogTest, RejectsBadOptionsAndUnknownWorlds) {
  const fs::path dir = FreshDir("bad");
  SimOptions options;
  options.world = "atlantis";
  EXPECT_EQ(SimulateToKeyframeLog(options, dir).status().code(), absl::StatusCode::kNotFound);
  options = {};
  options.keyframe_spacing_m = 0.0;
  EXPECT_EQ(SimulateToKeyframeLog(options, dir).status().code(),
            absl::StatusCode::kInvalidArgument);
  options = {};
  options.drift_fraction = -0.1;
  EXPECT_FALSE(options.Validate().ok());
  options = {};
  options.render.height = 0;
  EXPECT_FALSE(options.Validate().ok());
  EXPECT_FALSE(fs::exists(dir / kKeyframeLogFileName));
}

}  // namespace
}  // namespace loopmap::sim
