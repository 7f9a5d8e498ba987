#include "core/detection/proposed_loop_gate.h"

#include "gtest/gtest.h"

namespace loopmap {
namespace {

PoseGraph Line(int n) {
  PoseGraph graph;
  for (int i = 0; i < n; ++i) graph.nodes.push_back({NodeId(i), {double(i), 0, 0}, 0.06 * i});
  return graph;
}

ProposedLoop Proposal(int64_t node, Pose2 T_matched_query, double sigma = 0.05) {
  ProposedLoop loop;
  loop.matched_node = node;
  loop.T_matched_query = T_matched_query;
  loop.covariance = {sigma * sigma, 0, 0, 0, sigma * sigma, 0, 0, 0, 0.01 * 0.01};
  loop.score = 0.9;
  loop.source = "scan_matcher";
  return loop;
}

DetectionQuery Query(NodeId id, Pose2 estimate, double variance) {
  return DetectionQuery{id, estimate, variance, nullptr, nullptr, false};
}

auto NoStamps = [](double) { return std::optional<NodeId>(); };

TEST(ProposedLoopGateTest, ConsistentProposalIsAcceptedWithItsOwnRelativePose) {
  const PoseGraph graph = Line(10);
  // The robot thinks it is at (2.3, 0.1); it proposes 0.25 m ahead of node 2.
  const auto decision = GateProposedLoops(Query(NodeId(10), {2.3, 0.1, 0.02}, 0.6),
                                          {Proposal(2, {0.25, 0.05, 0.0})}, graph, NoStamps, {});
  ASSERT_TRUE(decision.ok()) << decision.status();
  ASSERT_TRUE(decision->accepted.has_value());
  EXPECT_EQ(decision->accepted->matched, NodeId(2));
  EXPECT_EQ(decision->accepted->evidence.T_matched_query.x, 0.25);
  EXPECT_EQ(decision->accepted->evidence.method, "proposed:scan_matcher");
  ASSERT_EQ(decision->audit.size(), 1u);
  EXPECT_EQ(decision->audit[0].outcome, "accepted");
  EXPECT_EQ(decision->audit[0].stage, "proposed_gate");
}

TEST(ProposedLoopGateTest, ProposalFarFromTheEstimateIsRejectedAndAudited) {
  const PoseGraph graph = Line(10);
  // Proposes the robot is at node 8 while the map puts it near node 2.
  const auto decision = GateProposedLoops(Query(NodeId(10), {2.3, 0.1, 0.0}, 0.6),
                                          {Proposal(8, {0.0, 0.0, 0.0})}, graph, NoStamps, {});
  ASSERT_TRUE(decision.ok());
  EXPECT_FALSE(decision->accepted.has_value());
  ASSERT_EQ(decision->audit.size(), 1u);
  EXPECT_EQ(decision->audit[0].outcome, "rejected");
  EXPECT_NE(decision->audit[0].reason.find("Mahalanobis"), std::string::npos);
  EXPECT_NE(decision->audit[0].thresholds.find("max_mahalanobis_sq"), std::string::npos);
}

TEST(ProposedLoopGateTest, TheMostConsistentOfSeveralIsChosen) {
  const PoseGraph graph = Line(10);
  const auto decision = GateProposedLoops(
      Query(NodeId(10), {3.0, 0.0, 0.0}, 0.6),
      {Proposal(2, {0.7, 0.0, 0.0}), Proposal(3, {0.02, 0.0, 0.0})}, graph, NoStamps, {});
  ASSERT_TRUE(decision.ok());
  ASSERT_TRUE(decision->accepted.has_value());
  EXPECT_EQ(decision->accepted->matched, NodeId(3));
}

TEST(ProposedLoopGateTest, UnknownNodeOrStampIsNotFound) {
  const PoseGraph graph = Line(5);
  auto unknown =
      GateProposedLoops(Query(NodeId(5), {}, 0.1), {Proposal(42, {})}, graph, NoStamps, {});
  EXPECT_EQ(unknown.status().code(), absl::StatusCode::kNotFound);
  EXPECT_NE(unknown.status().message().find("matched_node 42"), std::string::npos);
  ProposedLoop by_stamp = Proposal(0, {});
  by_stamp.matched_node.reset();
  by_stamp.matched_stamp = 12.5;
  auto no_stamp = GateProposedLoops(Query(NodeId(5), {}, 0.1), {by_stamp}, graph, NoStamps, {});
  EXPECT_EQ(no_stamp.status().code(), absl::StatusCode::kNotFound);
  auto stamp_found = GateProposedLoops(
      Query(NodeId(5), {1.0, 0, 0}, 0.1), {by_stamp}, graph,
      [](double stamp) { return stamp == 12.5 ? std::optional<NodeId>(NodeId(1)) : std::nullopt; },
      {});
  ASSERT_TRUE(stamp_found.ok());
  EXPECT_EQ(stamp_found->accepted->matched, NodeId(1));
}

}  // namespace
}  // namespace loopmap
