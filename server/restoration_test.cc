// Active validation and restoration through a real session on a SQLite file:
// a pending closure validated by the next match (paper Experiment 2), one
// invalidated by a match elsewhere and restored (Experiment 1), one that
// times out, an operator rollback with its dry run, and a restart with a
// closure pending.
#include "core/engine/restoration.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <future>
#include <numbers>

#include "absl/strings/str_format.h"
#include "core/engine/prepare_keyframe.h"
#include "core/graph/optimizer/se2_optimizer.h"
#include "core/graph/optimizer/se2_problem.h"
#include "gtest/gtest.h"
#include "server/map_session.h"
#include "server/proto_convert.h"
#include "server/testing/sqlite_session_test.h"
#include "server/testing/test_images.h"
#include "storage/sqlite/sqlite_map_store.h"

namespace loopmap {
namespace {

// Every edge visible at a version (from, to, kind, measurement, sigmas), in
// a comparable form; edge ids are left out (a replay writes new rows).
std::vector<std::array<double, 8>> Edges(MapStore& store, MapId map, VersionId version) {
  GraphPageRequest request;
  request.version = version;
  request.limit = 100000;
  absl::StatusOr<GraphPage> page = store.ReadGraph(map, request);
  EXPECT_TRUE(page.ok()) << page.status();
  std::vector<std::array<double, 8>> out;
  if (!page.ok()) return out;
  for (const StoredEdge& e : page->edges) {
    out.push_back({static_cast<double>(e.edge.from.value()), static_cast<double>(e.edge.to.value()),
                   static_cast<double>(e.edge.kind), e.edge.T_from_to.x, e.edge.T_from_to.y,
                   e.edge.T_from_to.theta, e.edge.variance, e.edge.theta_sigma});
  }
  return out;
}

// Poses and variances of every node at a version, in a comparable form.
std::vector<std::array<double, 5>> Poses(MapStore& store, MapId map, VersionId version) {
  GraphPageRequest request;
  request.version = version;
  request.limit = 100000;
  absl::StatusOr<GraphPage> page = store.ReadGraph(map, request);
  EXPECT_TRUE(page.ok()) << page.status();
  std::vector<std::array<double, 5>> out;
  if (!page.ok()) return out;
  for (const NodeRecord& node : page->nodes) {
    out.push_back({static_cast<double>(node.id.value()), node.T_world_node.x, node.T_world_node.y,
                   node.T_world_node.theta, node.variance});
  }
  return out;
}

class RestorationTest : public testing::SqliteSessionTest {
 protected:
  void SetUp() override {
    SqliteSessionTest::SetUp();
    // Every image closure is doubtful, so each one goes through validation.
    options_.engine.validation.uncertain_below_inliers = 100000;
    // ... and any verified match (the detector's minimum, 20) judges it.
    options_.engine.validation.validating_min_inliers = 20;
    Reopen();
  }

  // Sends the panorama of `place` as seen at the true heading, with the
  // odometry of the square drive below.
  absl::StatusOr<v1::KeyframeResult> Send(uint32_t place) {
    v1::Keyframe keyframe;
    keyframe.set_map("lab");
    keyframe.set_robot_id("r1");
    keyframe.set_seq(++seq_);
    keyframe.set_stamp(static_cast<double>(seq_));
    *keyframe.mutable_odometry() = ToProto(odom_);
    const int shift = static_cast<int>(std::lround(truth_.theta * 320 / (2 * std::numbers::pi)));
    keyframe.set_image(
        testing::EncodePng(testing::ShiftColumns(testing::PlaceImage(place), shift)));
    keyframe.set_panoramic(true);
    absl::StatusOr<v1::KeyframeResult> result = Submit(keyframe);
    ++step_;
    const bool corner = step_ % 4 == 0;
    const Pose2 motion = {1.0, 0.0, corner ? std::numbers::pi / 2 : 0.0};
    truth_ = Compose(truth_, motion);
    odom_ = Compose(odom_, {1.0, 0.0, motion.theta + 0.01});  // 0.01 rad/m bias.
    return result;
  }

  // Around the 4 x 4 m square (places 0..15), back at the start, where place
  // 0 is seen again: a closure with node 0, pending.
  v1::KeyframeResult DriveSquareAndRevisitTheStart() {
    for (uint32_t place = 0; place < 16; ++place) {
      auto result = Send(place);
      EXPECT_TRUE(result.ok()) << result.status();
    }
    auto revisit = Send(0);
    EXPECT_TRUE(revisit.ok()) << revisit.status();
    return revisit.ok() ? *revisit : v1::KeyframeResult();
  }

  int64_t seq_ = 0;
  int step_ = 0;
  Pose2 truth_;
  Pose2 odom_;
};

TEST_F(RestorationTest, AnUncertainClosureIsPendingAndTheRobotIsSentToValidateIt) {
  const v1::KeyframeResult revisit = DriveSquareAndRevisitTheStart();
  ASSERT_EQ(revisit.loop_outcome(), v1::LOOP_OUTCOME_CLOSURE_PENDING) << revisit.DebugString();
  EXPECT_EQ(revisit.closure().matched_node(), 0);
  const v1::NavigationTarget& navigation = revisit.navigation();
  EXPECT_EQ(navigation.mode(), v1::NAVIGATION_MODE_ACTIVE_VALIDATION);
  EXPECT_EQ(navigation.pending_closure(), revisit.closure().closure_id());
  EXPECT_EQ(navigation.target_node(), 0);
  ASSERT_TRUE(navigation.has_validation_node());
  // Node 0's only pre-commit neighbour is node 1.
  EXPECT_EQ(navigation.validation_node(), 1);
  EXPECT_EQ(navigation.validation_attempt(), 1);
  EXPECT_EQ(navigation.restoration_version(), revisit.map_version() - 1);
}

TEST_F(RestorationTest, AMatchNearTheMatchedNodeValidatesBothClosures) {
  const v1::KeyframeResult revisit = DriveSquareAndRevisitTheStart();
  ASSERT_EQ(revisit.loop_outcome(), v1::LOOP_OUTCOME_CLOSURE_PENDING);
  // One metre on, the robot sees place 1 again: node 1 is 1 m from node 0.
  auto next = Send(1);
  ASSERT_TRUE(next.ok()) << next.status();
  EXPECT_FALSE(next->has_revocation());
  ASSERT_EQ(next->loop_outcome(), v1::LOOP_OUTCOME_CLOSURE_ACCEPTED) << next->DebugString();
  EXPECT_EQ(next->closure().matched_node(), 1);
  EXPECT_NE(next->navigation().mode(), v1::NAVIGATION_MODE_ACTIVE_VALIDATION);
  const std::vector<ClosureRecord> closures = Closures();
  ASSERT_EQ(closures.size(), 2u);
  EXPECT_EQ(closures[0].state, ClosureState::kAccepted);
  EXPECT_NE(closures[0].reason.find("validated at attempt 1"), std::string::npos)
      << closures[0].reason;
  EXPECT_EQ(closures[1].state, ClosureState::kAccepted);
  auto restorations = store_->ListRestorations(map_.id);
  ASSERT_TRUE(restorations.ok());
  EXPECT_TRUE(restorations->empty());
}

// Back at the start, the robot sees a look-alike of place 1 (one metre on):
// a false closure with node 1. One metre on it really is at place 1 and
// matches node 1, which the paper's rule (within 1.25 x of node 1) takes as
// validation; but the match lies nearer where odometry alone puts the robot
// (0.35 m) than where the closure does (0.44 m: the solve moved the robot
// part of the way only), hence the small margin here.
TEST_F(RestorationTest, AMatchThatFavoursTheClosuresAbsenceInvalidatesIt) {
  for (const double margin : {-1.0, 0.05}) {
    SCOPED_TRACE(margin);
    TearDown();
    SetUp();
    options_.engine.validation.absence_margin_m = margin;
    Reopen();
    for (uint32_t place = 0; place < 16; ++place) ASSERT_TRUE(Send(place).ok());
    auto look_alike = Send(1);
    ASSERT_TRUE(look_alike.ok()) << look_alike.status();
    ASSERT_EQ(look_alike->loop_outcome(), v1::LOOP_OUTCOME_CLOSURE_PENDING);
    ASSERT_EQ(look_alike->closure().matched_node(), 1);
    auto next = Send(1);
    ASSERT_TRUE(next.ok()) << next.status();
    if (margin < 0) {
      // The paper's rule alone is fooled.
      EXPECT_FALSE(next->has_revocation()) << next->revocation().reason();
      EXPECT_EQ(Closures()[0].state, ClosureState::kAccepted) << Closures()[0].reason;
      continue;
    }
    ASSERT_TRUE(next->has_revocation()) << Closures()[0].reason;
    EXPECT_NE(next->revocation().reason().find("favours the closure's absence"), std::string::npos)
        << next->revocation().reason();
    EXPECT_EQ(Closures()[0].state, ClosureState::kRevoked);
  }
}

TEST_F(RestorationTest, AMatchTooWeakToJudgeCountsAsNoMatch) {
  const v1::KeyframeResult revisit = DriveSquareAndRevisitTheStart();
  ASSERT_EQ(revisit.loop_outcome(), v1::LOOP_OUTCOME_CLOSURE_PENDING);
  // Matches judge only with more inliers than these renderings give: the
  // revisit of place 1 that validated the closure above no longer does.
  options_.engine.validation.validating_min_inliers = 100000;
  Reopen();
  auto next = Send(1);
  ASSERT_TRUE(next.ok()) << next.status();
  EXPECT_FALSE(next->has_revocation());
  EXPECT_EQ(next->navigation().mode(), v1::NAVIGATION_MODE_ACTIVE_VALIDATION);
  EXPECT_EQ(next->navigation().validation_attempt(), 2);
  EXPECT_EQ(Closures()[0].state, ClosureState::kPending);
  auto second = Send(2);
  ASSERT_TRUE(second.ok()) << second.status();
  auto third = Send(3);
  ASSERT_TRUE(third.ok()) << third.status();
  ASSERT_TRUE(third->has_revocation()) << third->DebugString();
  EXPECT_NE(third->revocation().reason().find("no match of >= 100000 inliers in 3 attempts"),
            std::string::npos)
      << third->revocation().reason();
  // The weak match is named, with its inliers.
  EXPECT_NE(third->revocation().reason().find("the last attempt's best: node"), std::string::npos)
      << third->revocation().reason();
}

TEST_F(RestorationTest, AMatchElsewhereRestoresTheMapExactlyAndReplaysWithoutTheClosure) {
  const v1::KeyframeResult revisit = DriveSquareAndRevisitTheStart();
  ASSERT_EQ(revisit.loop_outcome(), v1::LOOP_OUTCOME_CLOSURE_PENDING);
  const VersionId restore_to(revisit.navigation().restoration_version());
  const auto poses_at_restoration_point = Poses(*store_, map_.id, restore_to);
  const auto edges_at_restoration_point = Edges(*store_, map_.id, restore_to);
  // One metre on, the robot sees place 9, across the square: the closure
  // with node 0 was false.
  auto next = Send(9);
  ASSERT_TRUE(next.ok()) << next.status();
  ASSERT_TRUE(next->has_revocation()) << next->DebugString();
  const v1::Revocation& revocation = next->revocation();
  ASSERT_EQ(revocation.revoked_closures_size(), 1);
  EXPECT_EQ(revocation.revoked_closures(0), revisit.closure().closure_id());
  EXPECT_EQ(revocation.restored_version(), restore_to.value());
  EXPECT_EQ(revocation.replayed_inputs(), 1);
  EXPECT_NE(revocation.reason().find("matched node 9"), std::string::npos) << revocation.reason();
  EXPECT_EQ(next->map_version(), revocation.new_head());
  EXPECT_NE(next->navigation().mode(), v1::NAVIGATION_MODE_ACTIVE_VALIDATION);

  // Exact: nodes 0..15 at the new head are the rows of the restoration point.
  const auto head = Poses(*store_, map_.id, VersionId());
  ASSERT_EQ(head.size(), 18u);
  EXPECT_EQ(std::vector(head.begin(), head.begin() + 16), poses_at_restoration_point);
  // ... and so are its edges; the replay added the two odometry edges only
  // (the false loop edge is gone).
  const auto head_edges = Edges(*store_, map_.id, VersionId());
  ASSERT_EQ(head_edges.size(), edges_at_restoration_point.size() + 2);
  EXPECT_EQ(std::vector(head_edges.begin(), head_edges.begin() + edges_at_restoration_point.size()),
            edges_at_restoration_point);
  for (size_t i = edges_at_restoration_point.size(); i < head_edges.size(); ++i) {
    EXPECT_EQ(head_edges[i][2], static_cast<double>(EdgeKind::kOdometry));
  }
  // The revisit was replayed as "no loop closure": node 16 is where odometry
  // alone puts it, as in memory.
  // The false closure had put it on node 0; replayed, it is where odometry
  // puts it: one step (1 m) from node 15, away from where the closure said.
  EXPECT_GT(std::hypot(head[16][1] - revisit.pose().x(), head[16][2] - revisit.pose().y()), 0.1);
  EXPECT_NEAR(std::hypot(head[16][1] - head[15][1], head[16][2] - head[15][2]), 1.0, 1e-6);
  auto replayed = store_->FindJournal(map_.id, "r1", 17);
  ASSERT_TRUE(replayed.ok() && replayed->has_value());
  v1::KeyframeResult replayed_ack;
  ASSERT_TRUE(replayed_ack.ParseFromString((*replayed)->response));
  EXPECT_NE(replayed_ack.loop_outcome(), v1::LOOP_OUTCOME_CLOSURE_PENDING);
  EXPECT_NE(replayed_ack.loop_outcome(), v1::LOOP_OUTCOME_CLOSURE_ACCEPTED);
  EXPECT_EQ(replayed_ack.pose().x(), head[16][1]);
  EXPECT_EQ(replayed_ack.pose().y(), head[16][2]);

  // Audited: the closure is revoked by the validator with the numbers, the
  // versions after the restoration point are abandoned, the restoration row
  // names the forced input.
  const std::vector<ClosureRecord> closures = Closures();
  ASSERT_GE(closures.size(), 1u);
  EXPECT_EQ(closures[0].state, ClosureState::kRevoked);
  auto versions = store_->ListVersions(map_.id);
  ASSERT_TRUE(versions.ok());
  int abandoned = 0;
  for (const VersionRecord& version : *versions) {
    if (version.id.value() > restore_to.value() && version.id.value() < revocation.new_head() - 1) {
      EXPECT_TRUE(version.abandoned) << version.id.value();
      abandoned += version.abandoned ? 1 : 0;
    }
    if (version.id.value() <= restore_to.value()) {
      EXPECT_FALSE(version.abandoned) << version.id.value();
    }
  }
  EXPECT_EQ(abandoned, 1);
  auto restorations = store_->ListRestorations(map_.id);
  ASSERT_TRUE(restorations.ok());
  ASSERT_EQ(restorations->size(), 1u);
  EXPECT_EQ((*restorations)[0].forced_seq, 17);
  EXPECT_EQ((*restorations)[0].actor, "validator");

  // A restart reads back the same map and keeps input 17 forced.
  const auto before = Poses(*store_, map_.id, VersionId());
  Reopen();
  EXPECT_EQ(session_->summary().node_count, 18);
  EXPECT_EQ(session_->summary().head_version, revocation.new_head());
  EXPECT_EQ(Poses(*store_, map_.id, VersionId()), before);
}

TEST_F(RestorationTest, NoMatchInThreeAttemptsRestores) {
  const v1::KeyframeResult revisit = DriveSquareAndRevisitTheStart();
  ASSERT_EQ(revisit.loop_outcome(), v1::LOOP_OUTCOME_CLOSURE_PENDING);
  auto first = Send(100);
  auto second = Send(101);
  ASSERT_TRUE(first.ok() && second.ok());
  EXPECT_FALSE(first->has_revocation());
  EXPECT_EQ(second->navigation().validation_attempt(), 3);
  auto third = Send(102);
  ASSERT_TRUE(third.ok()) << third.status();
  ASSERT_TRUE(third->has_revocation()) << third->DebugString();
  EXPECT_EQ(third->revocation().replayed_inputs(), 3);
  EXPECT_NE(third->revocation().reason().find("in 3 attempts"), std::string::npos);
  EXPECT_EQ(Closures()[0].state, ClosureState::kRevoked);
}

TEST_F(RestorationTest, APendingClosureSurvivesARestartAndIsStillRestorable) {
  const v1::KeyframeResult revisit = DriveSquareAndRevisitTheStart();
  ASSERT_EQ(revisit.loop_outcome(), v1::LOOP_OUTCOME_CLOSURE_PENDING);
  const auto poses_at_restoration_point =
      Poses(*store_, map_.id, VersionId(revisit.navigation().restoration_version()));
  // The closure's correction, which the absence test needs, is on the ack.
  const v1::Pose2D undo = revisit.navigation().undo_correction();
  EXPECT_GT(std::hypot(undo.x(), undo.y()), 0.01) << revisit.navigation().DebugString();
  Reopen();
  auto navigation = session_->navigation("r1");
  ASSERT_TRUE(navigation.ok());
  EXPECT_EQ(navigation->mode(), v1::NAVIGATION_MODE_ACTIVE_VALIDATION);
  EXPECT_EQ(navigation->undo_correction().x(), undo.x());
  EXPECT_EQ(navigation->undo_correction().y(), undo.y());
  EXPECT_EQ(navigation->undo_correction().theta(), undo.theta());
  auto next = Send(9);
  ASSERT_TRUE(next.ok()) << next.status();
  ASSERT_TRUE(next->has_revocation()) << next->DebugString();
  const auto head = Poses(*store_, map_.id, VersionId());
  EXPECT_EQ(std::vector(head.begin(), head.begin() + 16), poses_at_restoration_point);
}

TEST_F(RestorationTest, OperatorRollbackDryRunChangesNothingAndReportsWhatTheRollbackDoes) {
  // Validated, so the closure is accepted and moved the graph.
  ASSERT_EQ(DriveSquareAndRevisitTheStart().loop_outcome(), v1::LOOP_OUTCOME_CLOSURE_PENDING);
  ASSERT_TRUE(Send(1).ok());
  ASSERT_TRUE(Send(2).ok());
  const std::vector<ClosureRecord> closures = Closures();
  ASSERT_EQ(closures.size(), 3u);
  const auto versions_before = store_->ListVersions(map_.id);
  const auto poses_before = Poses(*store_, map_.id, VersionId());

  auto dry = session_->Rollback(closures[0].id, /*dry_run=*/true, "ana", "bad closure");
  ASSERT_TRUE(dry.ok()) << dry.status();
  EXPECT_TRUE(dry->dry_run);
  EXPECT_EQ(store_->ListVersions(map_.id)->size(), versions_before->size());
  EXPECT_EQ(Poses(*store_, map_.id, VersionId()), poses_before);
  EXPECT_EQ(Closures()[0].state, ClosureState::kAccepted);
  EXPECT_GE(dry->restoration.revocations.size(), 1u);
  EXPECT_GT(dry->moved.moved, 0);
  EXPECT_GT(dry->moved.max_moved_m, 0.0);

  auto real = session_->Rollback(closures[0].id, /*dry_run=*/false, "ana", "bad closure");
  ASSERT_TRUE(real.ok()) << real.status();
  EXPECT_EQ(Closures()[0].state, ClosureState::kRevoked);
  ASSERT_EQ(real->restoration.revocations.size(), dry->restoration.revocations.size());
  for (size_t i = 0; i < real->restoration.revocations.size(); ++i) {
    EXPECT_EQ(real->restoration.revocations[i].closure, dry->restoration.revocations[i].closure);
  }
  EXPECT_EQ(real->moved.moved, dry->moved.moved);
  EXPECT_DOUBLE_EQ(real->moved.max_moved_m, dry->moved.max_moved_m);
  EXPECT_EQ(real->restoration.actor, "operator:ana");
  // A revoked closure cannot be rolled back again; an unknown one is named.
  auto again = session_->Rollback(closures[0].id, false, "ana", "");
  EXPECT_EQ(again.status().code(), absl::StatusCode::kFailedPrecondition);
  auto unknown = session_->Rollback(ClosureId(99), true, "ana", "");
  EXPECT_EQ(unknown.status().code(), absl::StatusCode::kNotFound);
  // The robot hears of it with its next ack.
  auto next = Send(3);
  ASSERT_TRUE(next.ok());
  EXPECT_TRUE(next->has_revocation());
}

// The head map's largest distance from the converged least-squares solution
// of its own graph (every robot's first node fixed), read from the store.
double MaxDistanceFromOptimum(MapStore& store, MapId map) {
  GraphPageRequest request;
  request.limit = 100000;
  absl::StatusOr<GraphPage> page = store.ReadGraph(map, request);
  EXPECT_TRUE(page.ok()) << page.status();
  if (!page.ok()) return 1e9;
  PoseGraph graph;
  for (const NodeRecord& node : page->nodes) {
    graph.nodes.push_back({node.id, node.T_world_node, node.variance});
  }
  for (const StoredEdge& e : page->edges) graph.edges.push_back(e.edge);
  Se2OptimizerOptions tight;
  tight.initialization = Se2Initialization::kFromProblem;
  tight.function_tolerance = 1e-14;
  tight.parameter_tolerance = 1e-12;
  absl::StatusOr<Se2OptimizerResult> optimum = OptimizeSe2(Se2ProblemFromPoseGraph(graph), tight);
  EXPECT_TRUE(optimum.ok()) << optimum.status();
  if (!optimum.ok()) return 1e9;
  double worst = 0;
  for (size_t k = 0; k < graph.nodes.size(); ++k) {
    worst = std::max(worst, Distance(graph.nodes[k].T_world_node, optimum->poses[k]));
  }
  return worst;
}

// The incremental backend keeps its smoother between closures; a restoration
// by the validator, an operator's rollback and its dry run (on a copy of the
// map) must each leave it solving the graph that is there, not the one it
// had: after each, the next closures put the map at its graph's optimum.
TEST_F(RestorationTest, IncrementalBackendFollowsRestorationsAndRollbacks) {
  options_.engine.backend = GraphBackend::kIncremental;
  Reopen();
  ASSERT_EQ(DriveSquareAndRevisitTheStart().loop_outcome(), v1::LOOP_OUTCOME_CLOSURE_PENDING);
  EXPECT_LT(MaxDistanceFromOptimum(*store_, map_.id), 1e-3);
  auto restored = Send(9);  // Across the square: the pending closure was false.
  ASSERT_TRUE(restored.ok()) << restored.status();
  ASSERT_TRUE(restored->has_revocation());
  int closed = 0;
  for (uint32_t place : {2u, 3u, 4u}) {
    auto result = Send(place);
    ASSERT_TRUE(result.ok()) << result.status();
    closed += result->has_closure() ? 1 : 0;
    EXPECT_LT(MaxDistanceFromOptimum(*store_, map_.id), 1e-3) << "place " << place;
  }
  EXPECT_GE(closed, 2);
  std::vector<ClosureRecord> closures = Closures();
  const auto accepted = std::find_if(closures.begin(), closures.end(), [](const ClosureRecord& c) {
    return c.state == ClosureState::kAccepted;
  });
  ASSERT_NE(accepted, closures.end());
  ASSERT_TRUE(session_->Rollback(accepted->id, /*dry_run=*/true, "ana", "check").ok());
  ASSERT_TRUE(session_->Rollback(accepted->id, /*dry_run=*/false, "ana", "bad closure").ok());
  EXPECT_LT(MaxDistanceFromOptimum(*store_, map_.id), 1e-3);
  for (uint32_t place : {5u, 6u}) {
    auto result = Send(place);
    ASSERT_TRUE(result.ok()) << result.status();
    EXPECT_LT(MaxDistanceFromOptimum(*store_, map_.id), 1e-3) << "place " << place;
  }
  // Loops were closed after the rollback too, so the bound was tested with
  // the graph moving (0.01 rad/m of heading bias corrected).
  closures = Closures();
  EXPECT_GT(
      std::count_if(closures.begin(), closures.end(),
                    [](const ClosureRecord& c) { return c.state == ClosureState::kAccepted; }),
      0);
}

}  // namespace
}  // namespace loopmap
