#include "client/sim/world_map.h"

#include "gtest/gtest.h"
#include "opencv2/imgproc.hpp"

namespace loopmap::sim {
namespace {

TEST(RenderWorldMapTest, CoversTheWallsAndDrawsTrajectories) {
  absl::StatusOr<World> world = MakeWorld("loop");
  ASSERT_TRUE(world.ok());
  WorldMapOptions options;
  options.pixels_per_metre = 20;
  const cv::Scalar red(0, 0, 255);
  const cv::Mat map =
      RenderWorldMap(*world, {MapTrajectory{{{0, 0, 0}, {3, 0, 0}, {3, 4, 0}}, red}}, options);
  // 16 x 12 m of walls plus 1 m margins.
  EXPECT_EQ(map.cols, 18 * 20);
  EXPECT_EQ(map.rows, 14 * 20);
  EXPECT_EQ(map.type(), CV_8UC3);
  cv::Mat is_red;
  cv::inRange(map, cv::Scalar(0, 0, 200), cv::Scalar(60, 60, 255), is_red);
  EXPECT_GT(cv::countNonZero(is_red), 7 * 20);  // About 7 m of 2 px line.
  cv::Mat not_white;
  cv::inRange(map, cv::Scalar(0, 0, 0), cv::Scalar(250, 250, 250), not_white);
  EXPECT_GT(cv::countNonZero(not_white), 2 * (16 + 12) * 20 * 2);  // Walls, 4 px wide.
}

}  // namespace
}  // namespace loopmap::sim
