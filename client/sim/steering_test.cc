#include "client/sim/steering.h"

#include <cmath>
#include <numbers>

#include "gtest/gtest.h"

namespace loopmap::sim {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(SteerTest, ValidationGoalBeatsTheRecommendedHeading) {
  SteeringCommand command;
  command.validation_goal = Point2{0.2, 5.0};
  command.heading_world = 0.0;
  const SteeringDecision d = Steer({0.0, kPi / 2, kPi}, command);
  EXPECT_DOUBLE_EQ(d.relative_heading, kPi / 2);
  EXPECT_EQ(d.reason, SteeringReason::kValidationGoal);
  EXPECT_TRUE(d.drive);
  ASSERT_TRUE(d.goal_distance_m.has_value());
  EXPECT_NEAR(*d.goal_distance_m, std::hypot(0.2, 5.0), 1e-12);
}

TEST(SteerTest, ValidationBearingIsTakenFromTheCorrectedEstimate) {
  SteeringCommand command;
  command.T_world_estimate_sent = {0, 0, 0};
  // The ack moved the robot to (10, 0) facing -x: a goal at (0, 0) is ahead.
  command.T_world_estimate = {10, 0, kPi};
  command.validation_goal = Point2{0, 0};
  EXPECT_DOUBLE_EQ(Steer({0.0, kPi / 2, kPi}, command).relative_heading, 0.0);
}

TEST(SteerTest, ArrivedAtTheValidationGoalFollowsTheHeading) {
  SteeringCommand command;
  command.T_world_estimate = {1, 1, 0};
  command.validation_goal = Point2{1.2, 1.1};
  command.heading_world = kPi;
  const SteeringDecision d = Steer({0.0, kPi / 2, kPi}, command);
  EXPECT_DOUBLE_EQ(d.relative_heading, kPi);
  EXPECT_EQ(d.reason, SteeringReason::kRecommendedHeading);
}

TEST(SteerTest, RecommendedHeadingIsReadInTheFrameItWasSentIn) {
  SteeringCommand command;
  command.T_world_estimate_sent = {0, 0, 0.3};
  command.T_world_estimate = {0, 0, -0.5};  // Corrected in the same ack.
  command.heading_world = 0.3 + kPi / 2;    // The robot sent 0.3 + each free heading.
  const SteeringDecision d = Steer({-kPi / 2, 0.0, kPi / 2}, command);
  EXPECT_DOUBLE_EQ(d.relative_heading, kPi / 2);
  EXPECT_EQ(d.reason, SteeringReason::kRecommendedHeading);
}

TEST(SteerTest, WithoutATargetTakesTheLeastChange) {
  const SteeringDecision d = Steer({-kPi / 2, 0.39, kPi}, SteeringCommand{});
  EXPECT_DOUBLE_EQ(d.relative_heading, 0.39);
  EXPECT_EQ(d.reason, SteeringReason::kLeastChange);
}

TEST(SteerTest, NoFreeHeadingTurnsAroundInPlace) {
  SteeringCommand command;
  command.heading_world = 1.0;
  const SteeringDecision d = Steer({}, command);
  EXPECT_DOUBLE_EQ(d.relative_heading, kPi);
  EXPECT_FALSE(d.drive);
  EXPECT_EQ(d.reason, SteeringReason::kTurnAround);
}

TEST(ClosestHeadingTest, ComparesAnglesAcrossTheWrap) {
  EXPECT_DOUBLE_EQ(ClosestHeading({-1.0, 3.0}, -3.0), 3.0);
  EXPECT_DOUBLE_EQ(ClosestHeading({-1.0, 3.0}, -0.5), -1.0);
}

}  // namespace
}  // namespace loopmap::sim
