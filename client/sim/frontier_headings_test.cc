#include "client/sim/frontier_headings.h"

#include <numbers>

#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace loopmap::sim {
namespace {

using ::testing::DoubleNear;
using ::testing::ElementsAre;
using ::testing::IsEmpty;

constexpr double kPi = std::numbers::pi;

TEST(FreeFrontierHeadingsTest, StartOfLoopWorldOpensAheadBehindAndUpTheMiddleCorridor) {
  absl::StatusOr<World> world = MakeWorld("loop");
  ASSERT_TRUE(world.ok());
  FrontierOptions options;
  options.count = 4;  // Ahead, left, behind, right.
  // The bottom corridor runs along x; the middle corridor opens to +y; the
  // outer wall is 1.5 m below, less than 1.5 m + the 0.3 m margin.
  EXPECT_THAT(
      FreeFrontierHeadings(*world, {0, 0, 0}, options),
      ElementsAre(DoubleNear(0, 1e-12), DoubleNear(kPi / 2, 1e-12), DoubleNear(kPi, 1e-12)));
}

TEST(FreeFrontierHeadingsTest, HeadingsAreRelativeToTheRobot) {
  absl::StatusOr<World> world = MakeWorld("loop");
  ASSERT_TRUE(world.ok());
  FrontierOptions options;
  options.count = 4;
  // Facing +y at the same spot: the wall is now behind (pi), +x to the right.
  EXPECT_THAT(
      FreeFrontierHeadings(*world, {0, 0, kPi / 2}, options),
      ElementsAre(DoubleNear(0, 1e-12), DoubleNear(kPi / 2, 1e-12), DoubleNear(-kPi / 2, 1e-12)));
}

TEST(FreeFrontierHeadingsTest, BoxedInRobotHasNoFreeHeading) {
  World world("box");
  ASSERT_TRUE(world.AddWall({-1, -1}, {1, -1}, 1).ok());
  ASSERT_TRUE(world.AddWall({1, -1}, {1, 1}, 2).ok());
  ASSERT_TRUE(world.AddWall({1, 1}, {-1, 1}, 3).ok());
  ASSERT_TRUE(world.AddWall({-1, 1}, {-1, -1}, 4).ok());
  EXPECT_THAT(FreeFrontierHeadings(world, {0, 0, 0.3}), IsEmpty());
}

TEST(FreeFrontierHeadingsTest, AnObstacleBesideTheCentreRayBlocksTheRobotsWidth) {
  // A post 1 m ahead, 0.1-0.5 m to the left: the centre ray misses it, the
  // robot's left side would not.
  World world("post");
  ASSERT_TRUE(world.AddWall({1.0, 0.1}, {1.0, 0.5}, 1).ok());
  FrontierOptions options;
  options.count = 2;
  EXPECT_THAT(FreeFrontierHeadings(world, {0, 0, 0}, options), ElementsAre(DoubleNear(kPi, 1e-12)));
  options.robot_radius_m = 0.0;
  EXPECT_THAT(FreeFrontierHeadings(world, {0, 0, 0}, options),
              ElementsAre(DoubleNear(0, 1e-12), DoubleNear(kPi, 1e-12)));
}

TEST(FreeFrontierHeadingsTest, AWallJustBeyondTheClearDistancePlusMarginLeavesTheHeadingFree) {
  World world("wall");
  ASSERT_TRUE(world.AddWall({1.85, -2}, {1.85, 2}, 1).ok());
  FrontierOptions options;
  options.count = 1;
  EXPECT_THAT(FreeFrontierHeadings(world, {0, 0, 0}, options), ElementsAre(DoubleNear(0, 1e-12)));
  EXPECT_THAT(FreeFrontierHeadings(world, {0.1, 0, 0}, options), IsEmpty());  // 1.75 m < 1.8 m
}

TEST(FrontierOptionsTest, RejectsNonsense) {
  EXPECT_TRUE(FrontierOptions{}.Validate().ok());
  FrontierOptions options;
  options.count = 0;
  EXPECT_FALSE(options.Validate().ok());
  options = {};
  options.clear_m = -1;
  EXPECT_FALSE(options.Validate().ok());
  options = {};
  options.robot_radius_m = -0.1;
  EXPECT_FALSE(options.Validate().ok());
}

}  // namespace
}  // namespace loopmap::sim
