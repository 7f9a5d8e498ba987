#include "core/planning/loop_closing_planner.h"

#include <numbers>

#include "gtest/gtest.h"

namespace loopmap {
namespace {

constexpr double kPi = std::numbers::pi;

// A robot driving east along y = 0, a node a metre, variance +6 %/m.
PoseGraph Straight(int n) {
  PoseGraph graph;
  for (int i = 0; i < n; ++i) {
    graph.nodes.push_back({NodeId(i), {double(i), 0, 0}, 0.06 * i});
    if (i > 0)
      graph.edges.push_back(
          {NodeId(i - 1), NodeId(i), EdgeKind::kOdometry, {1, 0, 0}, 0.0, 0.05, std::nullopt});
  }
  return graph;
}

PlannerDecision Drive(const PoseGraph& graph, PlannerState& state, int node,
                      std::optional<NodeId> closed_with = std::nullopt,
                      std::vector<double> headings = {}) {
  PlannerInput input{graph, NodeId(node), node == 0 ? 0.0 : 1.0, closed_with, headings};
  PlannerDecision decision = PlanNextStep(state, input, PlannerOptions{});
  state = decision.state;
  return decision;
}

TEST(LoopClosingPlannerTest, DerivesThePapersDistancesFromTheOptions) {
  PlannerOptions options;
  EXPECT_DOUBLE_EQ(options.max_travel_m(), 25.0);
  EXPECT_DOUBLE_EQ(options.loop_closing_after_m(), 7.0);
}

TEST(LoopClosingPlannerTest, ExploresUntilDiThenTargetsTheLowestVarianceNode) {
  const PoseGraph graph = Straight(12);
  PlannerState state;
  for (int i = 0; i <= 7; ++i) {
    const PlannerDecision d = Drive(graph, state, i);
    EXPECT_EQ(d.state.mode, PlannerMode::kPureExploration) << "node " << i;
    EXPECT_FALSE(d.target.has_value());
  }
  const PlannerDecision d = Drive(graph, state, 8);  // D_F = 8 m > 7 m.
  EXPECT_EQ(d.state.mode, PlannerMode::kLoopClosing);
  ASSERT_TRUE(d.target.has_value());
  EXPECT_EQ(*d.target, NodeId(0));  // Variance 0, and 8 + 8 < 25.
}

TEST(LoopClosingPlannerTest, BeyondReachFallsBackToTheLowVarianceSetH) {
  // Robot at node 20 (variance 1.2): node 0 is 20 m away and D_F is 20 m, so
  // D_E[0] + D_F = 40 > 25; H = variance < 0.6 = nodes 0..9, none reachable
  // within D_max - D_F = 5 m, so the nearest of H (node 9) is the target.
  const PoseGraph graph = Straight(21);
  PlannerState state{PlannerMode::kLoopClosing, 19.0, std::nullopt};
  const PlannerDecision d = Drive(graph, state, 20);
  ASSERT_TRUE(d.target.has_value());
  EXPECT_EQ(*d.target, NodeId(9)) << d.reason;
  EXPECT_EQ(d.reason, "nearest node of H");
}

TEST(LoopClosingPlannerTest, InReachTheLowestVarianceMemberOfHIsChosen) {
  // D_F small (a closure happened recently elsewhere in the map), robot far:
  // node 0 is 30 m away (30 + 2 > 25), but H nodes within 25 - 2 = 23 m exist.
  const PoseGraph graph = Straight(31);
  PlannerState state{PlannerMode::kLoopClosing, 1.0, std::nullopt};
  const PlannerDecision d = Drive(graph, state, 30);
  ASSERT_TRUE(d.target.has_value());
  EXPECT_EQ(*d.target, NodeId(8)) << d.reason;  // 22 m away, lowest variance within reach.
}

TEST(LoopClosingPlannerTest, OnlyAClosureAtTheTargetOrItsNeighboursResetsDf) {
  const PoseGraph graph = Straight(15);
  PlannerState state;
  for (int i = 0; i <= 9; ++i) Drive(graph, state, i);
  ASSERT_EQ(state.target, NodeId(0));
  const double before = state.distance_since_closure_m;
  Drive(graph, state, 10, NodeId(5));  // A closure, but not at the target.
  EXPECT_GT(state.distance_since_closure_m, before);
  EXPECT_EQ(state.mode, PlannerMode::kLoopClosing);
  Drive(graph, state, 11, NodeId(1));  // Node 1 was node 0's odometry neighbour.
  EXPECT_EQ(state.distance_since_closure_m, 0.0);
  EXPECT_EQ(state.mode, PlannerMode::kPureExploration);
}

TEST(LoopClosingPlannerTest, ExplorationTakesTheLeastTurnThatIsNotExplored) {
  PoseGraph graph = Straight(3);
  // An old node right ahead of the robot (at x = 3).
  graph.nodes.push_back({NodeId(3), {3.0, 0.0, 0}, 0.5});
  PlannerState state;
  const PlannerDecision d = Drive(graph, state, 2, std::nullopt, {0.0, 0.5, 1.0, -1.2});
  ASSERT_TRUE(d.heading.has_value());
  // 0 and 0.5 lead onto node 3; 1.0 is the least turn that does not.
  EXPECT_DOUBLE_EQ(*d.heading, 1.0);
}

TEST(LoopClosingPlannerTest, ExplorationLooksAFewMetresAheadToLeaveAMappedArea) {
  PoseGraph graph = Straight(3);
  // Mapped ground 1-4 m straight ahead and 1-4 m to the left; to the right
  // only the first metre is mapped, then new ground.
  auto add = [&](double x, double y) {
    graph.nodes.push_back({NodeId(static_cast<int64_t>(graph.nodes.size())), {x, y, 0}, 0.5});
  };
  for (int k = 1; k <= 4; ++k) {
    add(2.0 + k, 0.0);
    add(2.0, 1.0 * k);
  }
  add(2.0, -1.0);
  PlannerState state;
  const PlannerDecision d = Drive(graph, state, 2, std::nullopt, {0.0, kPi / 2, -kPi / 2});
  ASSERT_TRUE(d.heading.has_value());
  // Every heading starts on mapped ground; only the right one leaves it.
  EXPECT_DOUBLE_EQ(*d.heading, -kPi / 2);
}

TEST(LoopClosingPlannerTest, ValidationSendsTheRobotToTheMatchedNodesLeastTurnNeighbour) {
  // A corridor 0..9 along x; the robot (node 9) was closed against node 5
  // and faces +x: node 6 needs no turn, node 4 a half turn.
  PoseGraph graph = Straight(10);
  graph.nodes[9].T_world_node = {5.1, 0.0, 0.0};
  PlannerState state;
  state.validation = PendingValidation{ClosureId(1), NodeId(5), VersionId(3), 8, 0, std::nullopt};
  PlannerDecision d = Drive(graph, state, 9, std::nullopt, {0.0, kPi});
  EXPECT_EQ(d.state.mode, PlannerMode::kActiveValidation);
  ASSERT_TRUE(d.state.validation->visit.has_value());
  EXPECT_EQ(*d.state.validation->visit, NodeId(6));
  EXPECT_EQ(d.target, NodeId(5));
  EXPECT_DOUBLE_EQ(*d.heading, 0.0);
  ASSERT_GE(d.state.validation->rings.size(), 1u);
  EXPECT_EQ(d.state.validation->rings[0].size(), 2u);  // Nodes 4 and 6.
  // Only pre-commit edges count: with the edges of node 5 -> 6 not yet
  // made, node 4 is the only neighbour.
  state.validation->pre_commit_edges = 5;
  state.validation->rings.clear();  // Found once per closure; this is another.
  d = Drive(graph, state, 9, std::nullopt, {0.0, kPi});
  EXPECT_EQ(*d.state.validation->visit, NodeId(4));
  // Validation over: the plan resumes in exploration.
  state.validation.reset();
  state.mode = PlannerMode::kActiveValidation;
  d = Drive(graph, state, 9, std::nullopt, {0.0, kPi});
  EXPECT_NE(d.state.mode, PlannerMode::kActiveValidation);
}

TEST(LoopClosingPlannerTest, LoopClosingHeadsTowardTheTarget) {
  const PoseGraph graph = Straight(10);
  PlannerState state{PlannerMode::kLoopClosing, 9.0, std::nullopt};
  // Node 0 lies behind the robot: back along the known corridor rather than
  // sideways or onward...
  PlannerDecision d = Drive(graph, state, 9, std::nullopt, {0.0, kPi / 2, kPi});
  ASSERT_TRUE(d.heading.has_value());
  EXPECT_NEAR(*d.heading, kPi, 1e-12);
  // ...but a new route close to the target's bearing is preferred to it.
  state = {PlannerMode::kLoopClosing, 9.0, std::nullopt};
  d = Drive(graph, state, 9, std::nullopt, {0.0, 2.3, kPi});
  EXPECT_NEAR(*d.heading, 2.3, 1e-12);
}

TEST(LoopClosingPlannerTest, TargetIsKeptForAFewMetresThenChosenAgain) {
  PoseGraph graph = Straight(12);
  PlannerState state;
  for (int i = 0; i <= 8; ++i) Drive(graph, state, i);
  ASSERT_EQ(state.target, NodeId(0));
  // Node 5 becomes the lowest-variance node (say, corrected by a closure
  // elsewhere); the plan notices only at the next re-choice, 2 m later.
  graph.nodes[0].variance = 1.0;
  graph.nodes[5].variance = 0.0;
  EXPECT_EQ(*Drive(graph, state, 9).target, NodeId(0));
  EXPECT_EQ(*Drive(graph, state, 10).target, NodeId(5));
}

}  // namespace
}  // namespace loopmap
