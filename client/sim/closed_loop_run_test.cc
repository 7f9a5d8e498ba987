#include "client/sim/closed_loop_run.h"

#include <cmath>
#include <functional>
#include <numbers>
#include <vector>

#include "gtest/gtest.h"

namespace loopmap::sim {
namespace {

constexpr double kPi = std::numbers::pi;

// A server stand-in: acks every keyframe with the pose and navigation that
// `answer` chooses, and keeps what it was sent.
class FakeExchange final : public KeyframeExchange {
 public:
  using AnswerFn = std::function<void(const v1::Keyframe&, v1::KeyframeResult&)>;
  explicit FakeExchange(AnswerFn answer) : answer_(std::move(answer)) {}

  absl::StatusOr<v1::KeyframeResult> Exchange(const v1::Keyframe& keyframe) override {
    sent.push_back(keyframe);
    v1::KeyframeResult ack;
    ack.set_acked_seq(keyframe.seq());
    ack.set_node_id(keyframe.seq());
    *ack.mutable_pose() = keyframe.odometry();  // An odometry-only map.
    answer_(keyframe, ack);
    return ack;
  }

  std::vector<v1::Keyframe> sent;

 private:
  AnswerFn answer_;
};

ClosedLoopOptions SmallRun(int steps) {
  ClosedLoopOptions options;
  options.map = "m";
  options.steps = steps;
  options.render.width = 64;
  options.render.height = 16;
  return options;
}

TEST(RunClosedLoopTest, EveryKeyframeCarriesImageDepthOdometryAndWorldFrameHeadings) {
  absl::StatusOr<World> world = MakeWorld("loop");
  ASSERT_TRUE(world.ok());
  FakeExchange server([](const v1::Keyframe&, v1::KeyframeResult&) {});
  absl::StatusOr<ClosedLoopRecord> record = RunClosedLoop(SmallRun(5), *world, server);
  ASSERT_TRUE(record.ok()) << record.status();
  ASSERT_EQ(server.sent.size(), 5u);
  for (size_t i = 0; i < server.sent.size(); ++i) {
    const v1::Keyframe& k = server.sent[i];
    EXPECT_EQ(k.seq(), static_cast<int64_t>(i));
    EXPECT_TRUE(k.panoramic());
    EXPECT_GT(k.image().size(), 100u);
    EXPECT_EQ(k.depth_size(), 64);
    const ClosedLoopStep& step = record->steps[i];
    ASSERT_EQ(k.frontier_headings_size(), static_cast<int>(step.free_relative.size()));
    for (int h = 0; h < k.frontier_headings_size(); ++h) {
      EXPECT_NEAR(WrapAngle(k.frontier_headings(h) - step.T_world_estimate_sent.theta -
                            step.free_relative[h]),
                  0.0, 1e-9);
    }
  }
  // No target: least change, straight along the bottom corridor.
  EXPECT_NEAR(record->steps.back().T_world_robot.x, 4.0, 1e-9);
  EXPECT_NEAR(record->steps.back().distance_m, 4.0, 1e-9);
}

TEST(RunClosedLoopTest, ObeysTheRecommendedHeading) {
  absl::StatusOr<World> world = MakeWorld("loop");
  ASSERT_TRUE(world.ok());
  // Always recommend the sent heading closest to world +y: the robot turns up
  // the middle corridor at the start.
  FakeExchange server([](const v1::Keyframe& k, v1::KeyframeResult& ack) {
    double best = k.frontier_headings(0);
    for (double h : k.frontier_headings()) {
      if (std::abs(WrapAngle(h - kPi / 2)) < std::abs(WrapAngle(best - kPi / 2))) best = h;
    }
    ack.mutable_navigation()->set_has_heading(true);
    ack.mutable_navigation()->set_heading(best);
  });
  absl::StatusOr<ClosedLoopRecord> record = RunClosedLoop(SmallRun(4), *world, server);
  ASSERT_TRUE(record.ok()) << record.status();
  EXPECT_GT(record->steps.back().T_world_robot.y, 2.5);
  EXPECT_EQ(record->steps.front().steering.reason, SteeringReason::kRecommendedHeading);
}

TEST(RunClosedLoopTest, HeadsForTheValidationNodeAndAdoptsTheAckPose) {
  absl::StatusOr<World> world = MakeWorld("loop");
  ASSERT_TRUE(world.ok());
  // The server says the robot is 1 m further along x than odometry thinks, and
  // asks it to validate at (-6.5, 0): behind it.
  FakeExchange server([](const v1::Keyframe& k, v1::KeyframeResult& ack) {
    ack.mutable_pose()->set_x(k.odometry().x() + 1.0);
    ack.mutable_navigation()->set_mode(v1::NAVIGATION_MODE_ACTIVE_VALIDATION);
    ack.mutable_navigation()->set_has_validation_node(true);
    ack.mutable_navigation()->mutable_validation_pose()->set_x(-6.5);
    ack.mutable_navigation()->set_has_heading(true);
    ack.mutable_navigation()->set_heading(k.frontier_headings(0));
  });
  absl::StatusOr<ClosedLoopRecord> record = RunClosedLoop(SmallRun(4), *world, server);
  ASSERT_TRUE(record.ok()) << record.status();
  EXPECT_LT(record->steps.back().T_world_robot.x, -2.5);
  EXPECT_EQ(record->steps[1].steering.reason, SteeringReason::kValidationGoal);
  // Step 1's estimate is step 0's adopted pose plus the odometry since.
  const ClosedLoopStep& s0 = record->steps[0];
  const ClosedLoopStep& s1 = record->steps[1];
  EXPECT_NEAR(s0.T_world_estimate.x, s0.T_odom_robot.x + 1.0, 1e-9);
  const Pose2 expected = Compose(s0.T_world_estimate, Between(s0.T_odom_robot, s1.T_odom_robot));
  EXPECT_NEAR(Distance(s1.T_world_estimate_sent, expected), 0.0, 1e-9);
}

TEST(RunClosedLoopTest, StopsAtANearbyValidationGoalInsteadOfDrivingPast) {
  absl::StatusOr<World> world = MakeWorld("loop");
  ASSERT_TRUE(world.ok());
  // Perfect odometry, so the estimate is the truth; the goal is 0.6 m ahead.
  FakeExchange server([](const v1::Keyframe& k, v1::KeyframeResult& ack) {
    if (k.seq() != 0) return;
    ack.mutable_navigation()->set_has_validation_node(true);
    ack.mutable_navigation()->mutable_validation_pose()->set_x(0.6);
  });
  ClosedLoopOptions options = SmallRun(3);
  options.robot.drift_fraction = 0.0;
  absl::StatusOr<ClosedLoopRecord> record = RunClosedLoop(options, *world, server);
  ASSERT_TRUE(record.ok()) << record.status();
  EXPECT_NEAR(record->steps[1].T_world_robot.x, 0.6, 1e-9);
  EXPECT_NEAR(record->steps[2].T_world_robot.x, 1.6, 1e-9);  // Then 1 m steps again.
}

TEST(RunClosedLoopTest, CountsRevocations) {
  absl::StatusOr<World> world = MakeWorld("loop");
  ASSERT_TRUE(world.ok());
  FakeExchange server([](const v1::Keyframe& k, v1::KeyframeResult& ack) {
    if (k.seq() == 2) ack.mutable_revocation()->add_revoked_closures(7);
  });
  absl::StatusOr<ClosedLoopRecord> record = RunClosedLoop(SmallRun(4), *world, server);
  ASSERT_TRUE(record.ok()) << record.status();
  EXPECT_EQ(record->revocations, 1);
}

TEST(RunClosedLoopTest, NeverDrivesThroughAWallOverALongRun) {
  absl::StatusOr<World> world = MakeWorld("aliased");
  ASSERT_TRUE(world.ok());
  // A contrary server: always recommends the sent heading furthest from ahead.
  FakeExchange server([](const v1::Keyframe& k, v1::KeyframeResult& ack) {
    const double ahead = k.odometry().theta();
    double worst = k.frontier_headings(0);
    for (double h : k.frontier_headings()) {
      if (std::abs(WrapAngle(h - ahead)) > std::abs(WrapAngle(worst - ahead))) worst = h;
    }
    ack.mutable_navigation()->set_has_heading(true);
    ack.mutable_navigation()->set_heading(worst);
  });
  absl::StatusOr<ClosedLoopRecord> record = RunClosedLoop(SmallRun(60), *world, server);
  ASSERT_TRUE(record.ok()) << record.status();
  for (size_t i = 1; i < record->steps.size(); ++i) {
    const Pose2& a = record->steps[i - 1].T_world_robot;
    const Pose2& b = record->steps[i].T_world_robot;
    const double d = Distance(a, b);
    if (d < 1e-9) continue;
    EXPECT_FALSE(world->Raycast({a.x, a.y}, std::atan2(b.y - a.y, b.x - a.x), d).has_value())
        << "step " << i;
  }
}

TEST(ClosedLoopOptionsTest, RequiresAMapAndAMoveShorterThanTheClearDistance) {
  ClosedLoopOptions options = SmallRun(3);
  EXPECT_TRUE(options.Validate().ok());
  options.map = "";
  EXPECT_FALSE(options.Validate().ok());
  options = SmallRun(3);
  options.move_m = 2.0;
  EXPECT_FALSE(options.Validate().ok());
}

}  // namespace
}  // namespace loopmap::sim
