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
  ASSERT_EQ(decision->accepted.size(), 1u);
  const AcceptedCandidate& accepted = decision->accepted[0].candidate;
  EXPECT_EQ(accepted.matched, NodeId(2));
  EXPECT_EQ(accepted.evidence.T_matched_query.x, 0.25);
  EXPECT_EQ(accepted.evidence.method, PoseMethod::kProposed);
  EXPECT_EQ(accepted.evidence.method_detail, "scan_matcher");
  EXPECT_EQ(PoseMethodText(accepted.evidence), "proposed:scan_matcher");
  EXPECT_EQ(decision->accepted[0].source, "scan_matcher");
  ASSERT_EQ(decision->audit.size(), 1u);
  EXPECT_EQ(decision->audit[0].outcome, AuditOutcome::kAccepted);
  EXPECT_EQ(decision->audit[0].stage, AuditStage::kProposedGate);
}

TEST(ProposedLoopGateTest, ProposalFarFromTheEstimateIsRejectedAndAudited) {
  const PoseGraph graph = Line(10);
  // Proposes the robot is at node 8 while the map puts it near node 2.
  const auto decision = GateProposedLoops(Query(NodeId(10), {2.3, 0.1, 0.0}, 0.6),
                                          {Proposal(8, {0.0, 0.0, 0.0})}, graph, NoStamps, {});
  ASSERT_TRUE(decision.ok());
  EXPECT_TRUE(decision->accepted.empty());
  ASSERT_EQ(decision->audit.size(), 1u);
  EXPECT_EQ(decision->audit[0].outcome, AuditOutcome::kRejected);
  EXPECT_NE(decision->audit[0].reason.find("Mahalanobis"), std::string::npos);
  EXPECT_EQ(decision->audit[0].thresholds, ProposedLoopOptions().Thresholds());
  EXPECT_EQ(decision->audit[0].thresholds[0].name, "max_mahalanobis_sq");
}

TEST(ProposedLoopGateTest, TheMostConsistentOfSeveralIsChosen) {
  const PoseGraph graph = Line(10);
  const auto decision = GateProposedLoops(
      Query(NodeId(10), {3.0, 0.0, 0.0}, 0.6),
      {Proposal(2, {0.7, 0.0, 0.0}), Proposal(3, {0.02, 0.0, 0.0})}, graph, NoStamps, {});
  ASSERT_TRUE(decision.ok());
  ASSERT_EQ(decision->accepted.size(), 1u);  // One per keyframe by default.
  EXPECT_EQ(decision->accepted[0].candidate.matched, NodeId(3));
  EXPECT_EQ(decision->audit[0].outcome, AuditOutcome::kNotSelected);
  EXPECT_EQ(decision->audit[1].outcome, AuditOutcome::kAccepted);
}

// With more allowed per keyframe (a pose-graph file's several loops on one
// node), every passing proposal is accepted, most consistent first, one per
// matched node; a failing one still is not.
TEST(ProposedLoopGateTest, SeveralPassingProposalsAreAcceptedWhenAllowed) {
  const PoseGraph graph = Line(10);
  ProposedLoopOptions options;
  options.max_accepted_per_keyframe = 3;
  const auto decision = GateProposedLoops(
      Query(NodeId(10), {3.0, 0.0, 0.0}, 0.6),
      {Proposal(2, {0.7, 0.0, 0.0}), Proposal(3, {0.02, 0.0, 0.0}), Proposal(3, {0.01, 0, 0}),
       Proposal(8, {0.0, 0.0, 0.0}), Proposal(4, {-1.05, 0.0, 0.0})},
      graph, NoStamps, options);
  ASSERT_TRUE(decision.ok()) << decision.status();
  ASSERT_EQ(decision->accepted.size(), 3u);
  EXPECT_EQ(decision->accepted[0].candidate.matched, NodeId(3));
  EXPECT_EQ(decision->accepted[0].candidate.evidence.T_matched_query.x, 0.01);
  EXPECT_EQ(decision->accepted[1].candidate.matched, NodeId(4));
  EXPECT_EQ(decision->accepted[2].candidate.matched, NodeId(2));
  ASSERT_EQ(decision->audit.size(), 5u);
  EXPECT_EQ(decision->audit[0].outcome, AuditOutcome::kAccepted);
  EXPECT_EQ(decision->audit[1].outcome,
            AuditOutcome::kNotSelected);  // Node 3 again, less consistent.
  EXPECT_EQ(decision->audit[2].outcome, AuditOutcome::kAccepted);
  EXPECT_EQ(decision->audit[3].outcome, AuditOutcome::kRejected);
  EXPECT_EQ(decision->audit[4].outcome, AuditOutcome::kAccepted);
  options.max_accepted_per_keyframe = 0;
  EXPECT_EQ(options.Validate().code(), absl::StatusCode::kInvalidArgument);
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
  ASSERT_EQ(stamp_found->accepted.size(), 1u);
  EXPECT_EQ(stamp_found->accepted[0].candidate.matched, NodeId(1));
}

}  // namespace
}  // namespace loopmap
