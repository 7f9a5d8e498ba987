#include "client/sim/renderer.h"

#include <cmath>
#include <limits>
#include <numbers>

#include "gtest/gtest.h"
#include "opencv2/features2d.hpp"
#include "opencv2/imgproc.hpp"

namespace loopmap::sim {
namespace {

constexpr double kPi = std::numbers::pi;

double MeanAbsDiff(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  const cv::Scalar m = cv::mean(diff);
  return (m[0] + m[1] + m[2]) / 3.0;
}

// Shifts columns right by `du` (wrapping): column u of the result is column
// u - du of the input.
cv::Mat ShiftRight(const cv::Mat& image, int du) {
  cv::Mat out(image.size(), image.type());
  const int w = image.cols;
  for (int u = 0; u < w; ++u) image.col(((u - du) % w + w) % w).copyTo(out.col(u));
  return out;
}

World Loop() {
  absl::StatusOr<World> world = MakeWorld("loop");
  EXPECT_TRUE(world.ok()) << world.status();
  return *std::move(world);
}

TEST(RenderPanoramaTest, HasTheRequestedShapeAndType) {
  const Panorama p = RenderPanorama(Loop(), {0, 0, 0});
  EXPECT_EQ(p.image.cols, 320);
  EXPECT_EQ(p.image.rows, 64);
  EXPECT_EQ(p.image.type(), CV_8UC3);
  EXPECT_EQ(p.depth.size(), 320u);
}

TEST(RenderPanoramaTest, SamePoseRendersIdentically) {
  const World world = Loop();
  const Pose2 pose{2.3, 0.4, 0.7};
  const Panorama a = RenderPanorama(world, pose), b = RenderPanorama(world, pose);
  EXPECT_EQ(MeanAbsDiff(a.image, b.image), 0.0);
  EXPECT_EQ(a.depth, b.depth);
}

// Pins core/panorama.h: turning left by d_theta moves the image right by
// d_theta * W / (2 pi) columns.
TEST(RenderPanoramaTest, TurningLeftShiftsTheImageRight) {
  const World world = Loop();
  const Pose2 pose{1.0, 0.2, 0.3};
  const Panorama base = RenderPanorama(world, pose);
  const int du = 20;
  const Panorama turned = RenderPanorama(world, {pose.x, pose.y, pose.theta + du * 2 * kPi / 320});
  EXPECT_LT(MeanAbsDiff(turned.image, ShiftRight(base.image, du)), 1.0);
  EXPECT_GT(MeanAbsDiff(turned.image, ShiftRight(base.image, -du)), 20.0);
  for (int u = 0; u < 320; ++u) {
    EXPECT_NEAR(turned.depth[u], base.depth[((u - du) % 320 + 320) % 320], 1e-4) << "u " << u;
  }
}

TEST(RenderPanoramaTest, ArbitraryTurnIsRecoveredAsAShiftWithinAColumn) {
  const World world = Loop();
  const Pose2 pose{-3.0, 9.1, 2.0};
  const double d_theta = 0.7;  // 35.65 columns.
  const Panorama base = RenderPanorama(world, pose);
  const Panorama turned = RenderPanorama(world, {pose.x, pose.y, pose.theta + d_theta});
  int best_du = 0;
  double best = std::numeric_limits<double>::infinity();
  for (int du = -160; du < 160; ++du) {
    const double d = MeanAbsDiff(turned.image, ShiftRight(base.image, du));
    if (d < best) best = d, best_du = du;
  }
  EXPECT_NEAR(best_du, d_theta * 320 / (2 * kPi), 1.0);
}

// A 5 x 5 m room, the robot off-centre and turned: every column's depth must
// be the analytic distance to the box along its bearing.
TEST(RenderPanoramaTest, DepthIsTheAnalyticDistanceToTheWalls) {
  World room("room");
  const double x0 = -2, x1 = 3, y0 = -1, y1 = 4;
  ASSERT_TRUE(room.AddWall({x0, y0}, {x1, y0}, 1).ok());
  ASSERT_TRUE(room.AddWall({x1, y0}, {x1, y1}, 2).ok());
  ASSERT_TRUE(room.AddWall({x1, y1}, {x0, y1}, 3).ok());
  ASSERT_TRUE(room.AddWall({x0, y1}, {x0, y0}, 4).ok());
  const Pose2 pose{0.5, 0.25, 0.3};
  const Panorama p = RenderPanorama(room, pose);
  for (int u = 0; u < 320; ++u) {
    const double bearing = kPi - 2 * kPi * (u + 0.5) / 320;
    const double c = std::cos(pose.theta + bearing), s = std::sin(pose.theta + bearing);
    double expected = std::numeric_limits<double>::infinity();
    if (c > 1e-12) expected = std::min(expected, (x1 - pose.x) / c);
    if (c < -1e-12) expected = std::min(expected, (x0 - pose.x) / c);
    if (s > 1e-12) expected = std::min(expected, (y1 - pose.y) / s);
    if (s < -1e-12) expected = std::min(expected, (y0 - pose.y) / s);
    EXPECT_NEAR(p.depth[u], expected, 1e-4) << "column " << u;
  }
  // The centre columns look straight ahead.
  const double ahead = (x1 - pose.x) / std::cos(pose.theta);
  EXPECT_NEAR(0.5 * (p.depth[159] + p.depth[160]), ahead, 0.02);
}

TEST(RenderPanoramaTest, RaysThatHitNothingSeeSkyAndFloorAndReportNoDepth) {
  const World empty("empty");
  const RenderOptions options;
  const Panorama p = RenderPanorama(empty, {0, 0, 0}, options);
  for (float d : p.depth) EXPECT_EQ(d, 0.0f);
  EXPECT_EQ(p.image.at<cv::Vec3b>(0, 5), options.sky_bgr);
  EXPECT_EQ(p.image.at<cv::Vec3b>(63, 5), options.floor_bgr);
}

// Anti-aliasing: a normal render is close to an 4x supersampled render
// averaged down, even where walls are far away.
TEST(RenderPanoramaTest, MatchesASupersampledReference) {
  const World world = Loop();
  const Pose2 pose{-6.5, 0.0, 0.0};  // Looking down the 13 m bottom corridor.
  RenderOptions fine;
  fine.width = 320 * 4;
  fine.height = 64 * 4;
  const Panorama normal = RenderPanorama(world, pose);
  cv::Mat reference;
  cv::resize(RenderPanorama(world, pose, fine).image, reference, cv::Size(320, 64), 0, 0,
             cv::INTER_AREA);
  EXPECT_LT(MeanAbsDiff(normal.image, reference), 12.0);
}

// The verifier will match ORB features between panoramas; a 64-row image
// needs a small patch, but then every view should offer hundreds.
TEST(RenderPanoramaTest, PanoramasOfferManyOrbKeypoints) {
  const World world = Loop();
  const cv::Ptr<cv::ORB> orb =
      cv::ORB::create(500, 1.2f, 3, /*edgeThreshold=*/8, 0, 2, cv::ORB::HARRIS_SCORE,
                      /*patchSize=*/15, /*fastThreshold=*/20);
  for (const Pose2& pose : {Pose2{0, 0, 0}, Pose2{3, 0, 0}, Pose2{6.5, 4.5, 1.0}}) {
    std::vector<cv::KeyPoint> keypoints;
    orb->detect(RenderPanorama(world, pose).image, keypoints);
    EXPECT_GT(keypoints.size(), 150u) << "at " << pose.x << ", " << pose.y;
  }
}

TEST(RenderOptionsTest, ValidateRejectsNonsense) {
  EXPECT_TRUE(RenderOptions{}.Validate().ok());
  RenderOptions o;
  o.width = 4;
  EXPECT_FALSE(o.Validate().ok());
  o = {};
  o.vertical_fov_rad = kPi;
  EXPECT_FALSE(o.Validate().ok());
  o = {};
  o.camera_height_m = 0;
  EXPECT_FALSE(o.Validate().ok());
}

TEST(RenderPanoramaTest, AliasedWorldLooksAlikeOneModuleApart) {
  absl::StatusOr<World> world = MakeWorld("aliased");
  ASSERT_TRUE(world.ok());
  const Panorama a = RenderPanorama(*world, {4.5, 0, 0});
  const Panorama same = RenderPanorama(*world, {4.5 + 9.0, 0, 0});
  const Panorama other = RenderPanorama(*world, {4.5 + 3.0, 0, 0});
  EXPECT_LT(MeanAbsDiff(a.image, same.image), 0.5 * MeanAbsDiff(a.image, other.image));
}

}  // namespace
}  // namespace loopmap::sim
