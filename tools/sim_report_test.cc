#include "tools/sim_report.h"

#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace loopmap {
namespace {

using ::testing::ElementsAre;

// A straight run along x, 1 m per keyframe; odometry drifts 10 cm in y per
// metre, the map is exact.
sim::ClosedLoopRecord StraightRun(int n) {
  sim::ClosedLoopRecord record;
  for (int i = 0; i < n; ++i) {
    sim::ClosedLoopStep step;
    step.seq = i;
    step.distance_m = i;
    step.T_world_robot = {static_cast<double>(i), 0, 0};
    step.T_odom_robot = {static_cast<double>(i), 0.1 * i, 0};
    record.steps.push_back(step);
  }
  return record;
}

FullGraph MapOf(const sim::ClosedLoopRecord& record, const std::string& robot) {
  FullGraph graph;
  for (const sim::ClosedLoopStep& step : record.steps) {
    v1::GraphNode node;
    node.set_id(step.seq);
    node.set_seq(step.seq);
    node.set_robot_id(robot);
    node.mutable_pose()->set_x(step.T_world_robot.x);
    graph.nodes.push_back(node);
  }
  return graph;
}

v1::Closure ClosureOf(int64_t id, int64_t query, int64_t matched, v1::ClosureState state) {
  v1::Closure c;
  c.set_id(id);
  c.set_query_node(query);
  c.set_matched_node(matched);
  c.set_state(state);
  return c;
}

TEST(StretchesBetweenTest, IncludesTheStartAndTheEnd) {
  EXPECT_THAT(StretchesBetween({30, 10}, 45), ElementsAre(10, 20, 15));
  EXPECT_THAT(StretchesBetween({}, 45), ElementsAre(45));
}

TEST(JudgeSimRunTest, ClassifiesClosuresByTruthDistanceAndState) {
  sim::ClosedLoopRecord record = StraightRun(40);
  record.steps[12].ack.mutable_revocation()->add_revoked_closures(3);
  record.steps[11].ack.mutable_navigation()->set_mode(v1::NAVIGATION_MODE_ACTIVE_VALIDATION);
  const FullGraph graph = MapOf(record, "r");
  const std::vector<v1::Closure> closures = {
      ClosureOf(1, 10, 9, v1::CLOSURE_STATE_ACCEPTED),   // 1 m: true
      ClosureOf(2, 36, 5, v1::CLOSURE_STATE_ACCEPTED),   // 31 m: false, left
      ClosureOf(3, 12, 2, v1::CLOSURE_STATE_REVOKED),    // 10 m: false, caught
      ClosureOf(4, 20, 19, v1::CLOSURE_STATE_REVOKED),   // 1 m: true, revoked anyway
      ClosureOf(5, 30, 28, v1::CLOSURE_STATE_PENDING),   // 2 m: not false (> 2 m is)
      ClosureOf(6, 31, 1, v1::CLOSURE_STATE_REJECTED),   // never in the map
      ClosureOf(7, 99, 1, v1::CLOSURE_STATE_ACCEPTED)};  // another robot's node: skipped
  const SimRunReport report = JudgeSimRun(record, graph, closures, "r");
  EXPECT_EQ(report.closures.size(), 6u);
  EXPECT_EQ(report.accepted, 2);
  EXPECT_EQ(report.pending, 1);
  EXPECT_EQ(report.revoked, 2);
  EXPECT_EQ(report.false_proposed, 2 + 0 + 0);  // Closures 2 and 3; 6 was only rejected.
  EXPECT_EQ(report.false_left, 1);
  EXPECT_EQ(report.false_revoked, 1);
  EXPECT_EQ(report.true_revoked, 1);
  EXPECT_EQ(report.restorations, 1);
  EXPECT_EQ(report.validation_keyframes, 1);
  EXPECT_DOUBLE_EQ(report.max_reach_m, 39);
  // Accepted at 10 m and 36 m of a 39 m run.
  EXPECT_THAT(report.stretches_m, ElementsAre(10, 26, 3));
  EXPECT_DOUBLE_EQ(report.max_stretch_m, 26);
  EXPECT_NEAR(report.stretches_under_max_travel, 2.0 / 3.0, 1e-12);
  EXPECT_EQ(report.error.compared, 40);
  EXPECT_NEAR(report.error.map_rmse_m, 0.0, 1e-12);
  EXPECT_GT(report.error.odometry_rmse_m, 1.0);
}

TEST(JudgeSimRunTest, NodesOfOtherRobotsAreNotJudged) {
  const sim::ClosedLoopRecord record = StraightRun(5);
  const SimRunReport report = JudgeSimRun(record, MapOf(record, "other"),
                                          {ClosureOf(1, 3, 0, v1::CLOSURE_STATE_ACCEPTED)}, "r");
  EXPECT_TRUE(report.closures.empty());
  EXPECT_THAT(report.stretches_m, ElementsAre(4));
}

}  // namespace
}  // namespace loopmap
