#include "client/sim/sim_robot.h"

#include <numbers>

#include "gtest/gtest.h"

namespace loopmap::sim {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(SimRobotTest, TruthFollowsTheCommandsExactly) {
  SimRobot robot(SimRobotOptions{}, 7);
  robot.Move(0.0, 1.0);
  robot.Move(kPi / 2, 2.0);
  EXPECT_NEAR(robot.T_world_robot().x, 1.0, 1e-9);
  EXPECT_NEAR(robot.T_world_robot().y, 2.0, 1e-9);
  EXPECT_NEAR(robot.T_world_robot().theta, kPi / 2, 1e-9);
  EXPECT_DOUBLE_EQ(robot.distance_m(), 3.0);
}

TEST(SimRobotTest, PerfectOdometryWithoutDrift) {
  SimRobotOptions options;
  options.drift_fraction = 0.0;
  SimRobot robot(options, 7);
  for (int i = 0; i < 10; ++i) robot.Move(i % 3 == 0 ? 0.4 : 0.0, 1.0);
  EXPECT_NEAR(Distance(robot.T_odom_robot(), robot.T_world_robot()), 0.0, 1e-9);
}

TEST(SimRobotTest, OdometryDriftsWithDistanceAndIsDeterministicPerSeed) {
  auto drive = [](uint64_t seed) {
    SimRobot robot(SimRobotOptions{}, seed);
    for (int lap = 0; lap < 2; ++lap) {
      for (int side = 0; side < 4; ++side) {
        for (int i = 0; i < 10; ++i) robot.Move(i == 0 ? kPi / 2 : 0.0, 1.0);
      }
    }
    return robot;
  };
  const SimRobot a = drive(3), b = drive(3), c = drive(4);
  EXPECT_EQ(a.T_odom_robot(), b.T_odom_robot());
  EXPECT_NE(a.T_odom_robot(), c.T_odom_robot());
  // 80 m round a 10 m square: a few percent of distance, not zero, not wild.
  const double error = Distance(a.T_odom_robot(), a.T_world_robot());
  EXPECT_GT(error, 0.2);
  EXPECT_LT(error, 16.0);
}

}  // namespace
}  // namespace loopmap::sim
