// An operator's approval of a pending closure, through a real session on a
// SQLite file: the closure is accepted at once and its robot stops
// validating it; a dry run changes nothing; the approval survives a restart
// and holds when a rollback of an earlier closure replays its input.
//
// The closures are the robot's own proposals (deterministic, no images): a
// proposal scored below proposed_uncertain_below_score is held pending.
#include <cmath>
#include <numbers>

#include "gtest/gtest.h"
#include "server/map_session.h"
#include "server/proto_convert.h"
#include "server/testing/sqlite_session_test.h"

namespace loopmap {
namespace {

class ApprovalTest : public testing::SqliteSessionTest {
 protected:
  void SetUp() override {
    SqliteSessionTest::SetUp();
    options_.engine.validation.proposed_uncertain_below_score = 0.5;
    Reopen();
  }

  // Keyframe k of a drive out along x (k = 0..3) and back (k >= 4): keyframe
  // 4 + j stands where keyframe 2 - j stood. `loop_to` proposes an exact loop
  // to that node with the robot's `score`.
  absl::StatusOr<v1::KeyframeResult> Send(int k, std::optional<int64_t> loop_to = std::nullopt,
                                          double score = 0.9) {
    const Pose2 pose = k <= 3 ? Pose2{double(k), 0.0, 0.0} : Pose2{6.0 - k, 0.0, std::numbers::pi};
    v1::Keyframe keyframe;
    keyframe.set_map("lab");
    keyframe.set_robot_id("r1");
    keyframe.set_seq(k + 1);
    keyframe.set_stamp(k);
    *keyframe.mutable_odometry() = ToProto(pose);
    if (loop_to) {
      const Pose2 matched{double(*loop_to), 0.0, 0.0};
      v1::ProposedLoop* loop = keyframe.add_proposed_loops();
      loop->set_matched_node(*loop_to);
      *loop->mutable_relative_pose() = ToProto(Compose(Inverse(matched), pose));
      for (double c : {0.01, 0.0, 0.0, 0.0, 0.01, 0.0, 0.0, 0.0, 0.001}) loop->add_covariance(c);
      loop->set_score(score);
      loop->set_source("test");
    }
    return Submit(keyframe);
  }

  std::vector<ClosureTransition> Transitions(ClosureId id) {
    auto detail = store_->GetClosure(map_.id, id);
    EXPECT_TRUE(detail.ok()) << detail.status();
    return detail.ok() ? detail->transitions : std::vector<ClosureTransition>();
  }
};

TEST_F(ApprovalTest, ApprovingAcceptsThePendingClosureFreesItsRobotAndSurvivesARestart) {
  for (int k = 0; k < 5; ++k) ASSERT_TRUE(Send(k).ok());
  auto pending = Send(5, /*loop_to=*/1, /*score=*/0.1);
  ASSERT_TRUE(pending.ok()) << pending.status();
  ASSERT_EQ(pending->loop_outcome(), v1::LOOP_OUTCOME_CLOSURE_PENDING) << pending->DebugString();
  ASSERT_EQ(pending->navigation().mode(), v1::NAVIGATION_MODE_ACTIVE_VALIDATION);
  const ClosureId closure(pending->closure().closure_id());
  const size_t versions_before = store_->ListVersions(map_.id)->size();

  auto dry = session_->Approve(closure, /*dry_run=*/true, "ana", "seen on camera");
  ASSERT_TRUE(dry.ok()) << dry.status();
  EXPECT_TRUE(dry->dry_run);
  EXPECT_EQ(dry->released_robot, "r1");
  EXPECT_EQ(Closures()[0].state, ClosureState::kPending);
  EXPECT_EQ(store_->ListVersions(map_.id)->size(), versions_before);
  EXPECT_TRUE(store_->ListApprovals(map_.id)->empty());

  auto approved = session_->Approve(closure, /*dry_run=*/false, "ana", "seen on camera");
  ASSERT_TRUE(approved.ok()) << approved.status();
  EXPECT_EQ(approved->approval.version, dry->approval.version);
  EXPECT_EQ(Closures()[0].state, ClosureState::kAccepted);
  EXPECT_EQ(store_->ListVersions(map_.id)->size(), versions_before + 1);
  EXPECT_EQ(session_->summary().head_version, approved->approval.version.value());
  const std::vector<ClosureTransition> transitions = Transitions(closure);
  ASSERT_EQ(transitions.size(), 2u);
  EXPECT_EQ(transitions[1].from, ClosureState::kPending);
  EXPECT_EQ(transitions[1].to, ClosureState::kAccepted);
  EXPECT_EQ(transitions[1].actor, "operator:ana");
  EXPECT_EQ(transitions[1].version, approved->approval.version);
  auto approvals = store_->ListApprovals(map_.id);
  ASSERT_TRUE(approvals.ok());
  ASSERT_EQ(approvals->size(), 1u);
  EXPECT_EQ((*approvals)[0].robot_id, "r1");
  EXPECT_EQ((*approvals)[0].seq, 6);
  EXPECT_EQ((*approvals)[0].matched, NodeId(1));
  EXPECT_EQ((*approvals)[0].reason, "seen on camera");

  // Only a pending closure can be approved; an unknown one is named.
  EXPECT_EQ(session_->Approve(closure, false, "ana", "").status().code(),
            absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(session_->Approve(ClosureId(99), true, "ana", "").status().code(),
            absl::StatusCode::kNotFound);

  // A restart (the robot's last ack still says "validating") keeps the
  // closure accepted and the robot free: its next keyframe is no validation
  // step, and a no-match streak never restores the approved closure.
  Reopen();
  EXPECT_EQ(Closures()[0].state, ClosureState::kAccepted);
  for (int k = 6; k < 10; ++k) {
    auto next = Send(k);
    ASSERT_TRUE(next.ok()) << next.status();
    EXPECT_FALSE(next->has_revocation()) << next->DebugString();
    EXPECT_NE(next->navigation().mode(), v1::NAVIGATION_MODE_ACTIVE_VALIDATION);
  }
  EXPECT_EQ(Closures()[0].state, ClosureState::kAccepted);
  EXPECT_TRUE(store_->ListRestorations(map_.id)->empty());
}

TEST_F(ApprovalTest, WithoutApprovalThePendingClosureIsRestoredByItsValidation) {
  // The control for the test above: the same drive, nobody approves, and
  // the validation's no-match streak revokes the closure.
  for (int k = 0; k < 5; ++k) ASSERT_TRUE(Send(k).ok());
  ASSERT_EQ(Send(5, 1, 0.1)->loop_outcome(), v1::LOOP_OUTCOME_CLOSURE_PENDING);
  bool restored = false;
  for (int k = 6; k < 10; ++k) restored = restored || Send(k)->has_revocation();
  EXPECT_TRUE(restored);
  EXPECT_EQ(Closures()[0].state, ClosureState::kRevoked);
}

TEST_F(ApprovalTest, AnApprovalHoldsWhenARollbackReplaysItsInput) {
  for (int k = 0; k < 5; ++k) ASSERT_TRUE(Send(k).ok());
  // Keyframe 5 closes with node 1 (accepted), keyframe 6 with node 0
  // (pending, then approved).
  auto earlier = Send(5, 1, 0.9);
  ASSERT_EQ(earlier->loop_outcome(), v1::LOOP_OUTCOME_CLOSURE_ACCEPTED) << earlier->DebugString();
  auto pending = Send(6, 0, 0.1);
  ASSERT_EQ(pending->loop_outcome(), v1::LOOP_OUTCOME_CLOSURE_PENDING) << pending->DebugString();
  ASSERT_TRUE(
      session_->Approve(ClosureId(pending->closure().closure_id()), false, "ana", "ok").ok());
  ASSERT_TRUE(Send(7).ok());
  Reopen();  // The approval is read back from the store, not kept in memory.

  auto rollback =
      session_->Rollback(ClosureId(earlier->closure().closure_id()), false, "ben", "wrong");
  ASSERT_TRUE(rollback.ok()) << rollback.status();
  // The replay made keyframe 6's closure again, and accepted it at once.
  const std::vector<ClosureRecord> closures = Closures();
  const ClosureRecord* replayed = nullptr;
  for (const ClosureRecord& closure : closures) {
    if (closure.id.value() > pending->closure().closure_id()) replayed = &closure;
  }
  ASSERT_NE(replayed, nullptr);
  EXPECT_EQ(replayed->matched, NodeId(0));
  EXPECT_EQ(replayed->query, NodeId(6));
  EXPECT_EQ(replayed->state, ClosureState::kAccepted) << replayed->reason;
  const std::vector<ClosureTransition> transitions = Transitions(replayed->id);
  ASSERT_EQ(transitions.size(), 2u);
  EXPECT_EQ(transitions[0].to, ClosureState::kPending);
  EXPECT_EQ(transitions[1].to, ClosureState::kAccepted);
  EXPECT_EQ(transitions[1].actor, "operator:ana");
  EXPECT_NE(transitions[1].reason.find("holds in this replay"), std::string::npos);
  // ... and the robot is not sent to validate it.
  auto navigation = session_->navigation("r1");
  ASSERT_TRUE(navigation.ok());
  EXPECT_NE(navigation->mode(), v1::NAVIGATION_MODE_ACTIVE_VALIDATION);
  auto next = Send(8);
  ASSERT_TRUE(next.ok());
  EXPECT_NE(next->navigation().mode(), v1::NAVIGATION_MODE_ACTIVE_VALIDATION);
}

}  // namespace
}  // namespace loopmap
