// What MemoryMapStore adds to the MapStore contract: fault injection and
// abandoned versions (the shared behaviour is in map_store_contract_test.cc).
#include "storage/memory/memory_map_store.h"

#include <vector>

#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace loopmap {
namespace {

using ::testing::HasSubstr;
using ::testing::SizeIs;

GraphEdge OdometryEdge(int64_t from, int64_t to) {
  GraphEdge edge;
  edge.from = NodeId(from);
  edge.to = NodeId(to);
  return edge;
}

JournaledEdit Keyframe(int64_t n) {
  JournaledEdit item;
  item.journal = {"r1", n, 0.1 * n, "in", "ack", std::nullopt};
  item.edit.version = {
      VersionId(n), n > 0 ? VersionId(n - 1) : VersionId(), "keyframe", n, false, ""};
  item.edit.node.id = NodeId(n);
  item.edit.node.created_version = VersionId(n);
  if (n > 0) item.edit.odometry_edge = OdometryEdge(n - 1, n);
  return item;
}

class MemoryMapStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto map = store_.CreateMap("lab", "");
    ASSERT_TRUE(map.ok());
    map_ = map->id;
  }
  absl::Status CommitOne(int64_t n) {
    std::vector<JournaledEdit> batch = {Keyframe(n)};
    return store_.Commit(map_, batch);
  }

  FakeClock clock_{42};
  MemoryMapStore store_{&clock_};
  MapId map_;
};

TEST_F(MemoryMapStoreTest, CreatedMapIsStampedByTheGivenClock) {
  auto map = store_.GetMap("lab");
  ASSERT_TRUE(map.ok());
  EXPECT_EQ(map->created_micros, 42);
}

TEST_F(MemoryMapStoreTest, FailCommitAfterFailsTheNthCommitAndStoresNothing) {
  store_.FailCommitAfter(2, absl::UnavailableError("disk on fire"));
  EXPECT_TRUE(CommitOne(0).ok());
  EXPECT_TRUE(CommitOne(1).ok());
  absl::Status failed = CommitOne(2);
  EXPECT_EQ(failed.code(), absl::StatusCode::kUnavailable);
  EXPECT_THAT(failed.message(), HasSubstr("disk on fire"));
  auto journal = store_.FindJournal(map_, "r1", 2);
  ASSERT_TRUE(journal.ok());
  EXPECT_FALSE(journal->has_value());
  // Not sticky: the next commit succeeds.
  EXPECT_TRUE(CommitOne(2).ok());
  EXPECT_EQ(store_.successful_commits(), 3);
  auto loaded = store_.LoadMap(map_);
  ASSERT_TRUE(loaded.ok());
  EXPECT_THAT(loaded->nodes, SizeIs(3));
}

TEST_F(MemoryMapStoreTest, StickyFailureFailsEveryLaterCommitUntilCleared) {
  store_.FailCommitAfter(0, absl::UnavailableError("dead disk"), /*sticky=*/true);
  EXPECT_FALSE(CommitOne(0).ok());
  EXPECT_FALSE(CommitOne(0).ok());
  store_.ClearCommitFailure();
  EXPECT_TRUE(CommitOne(0).ok());
  EXPECT_EQ(store_.successful_commits(), 1);
}

TEST_F(MemoryMapStoreTest, HeadSkipsAbandonedVersions) {
  ASSERT_TRUE(CommitOne(0).ok());
  ASSERT_TRUE(CommitOne(1).ok());
  ASSERT_TRUE(CommitOne(2).ok());
  ASSERT_TRUE(store_.MarkAbandoned(map_, VersionId(2), "false closure").ok());
  auto loaded = store_.LoadMap(map_);
  ASSERT_TRUE(loaded.ok());
  EXPECT_EQ(loaded->head, VersionId(1));
  EXPECT_THAT(loaded->nodes, SizeIs(2));
  EXPECT_THAT(loaded->edges, SizeIs(1));
  GraphPageRequest at_abandoned;
  at_abandoned.version = VersionId(2);
  auto old = store_.ReadGraph(map_, at_abandoned);
  ASSERT_TRUE(old.ok());
  EXPECT_THAT(old->nodes, SizeIs(3));
  EXPECT_EQ(store_.MarkAbandoned(map_, VersionId(9), "").code(), absl::StatusCode::kNotFound);
}

TEST_F(MemoryMapStoreTest, ClosureTransitionsAreRecorded) {
  ASSERT_TRUE(CommitOne(0).ok());
  JournaledEdit item = Keyframe(1);
  ClosureRecord closure;
  closure.id = ClosureId(0);
  closure.query = NodeId(1);
  closure.matched = NodeId(0);
  closure.state = ClosureState::kPending;
  closure.created_version = VersionId(1);
  closure.detector = ClosureDetector::kRankBased;
  item.edit.closure = closure;
  ASSERT_TRUE(store_.Commit(map_, {&item, 1}).ok());
  JournaledEdit later = Keyframe(2);
  closure.state = ClosureState::kAccepted;
  later.edit.closure = closure;
  ASSERT_TRUE(store_.Commit(map_, {&later, 1}).ok());
  auto transitions = store_.ClosureTransitions(map_, ClosureId(0));
  ASSERT_TRUE(transitions.ok());
  ASSERT_THAT(*transitions, SizeIs(2));
  EXPECT_EQ((*transitions)[0].from, std::nullopt);
  EXPECT_EQ((*transitions)[0].to, ClosureState::kPending);
  EXPECT_EQ((*transitions)[1].from, ClosureState::kPending);
  EXPECT_EQ((*transitions)[1].to, ClosureState::kAccepted);
  EXPECT_EQ((*transitions)[1].version, VersionId(2));
}

// A restoration to version 1 of keyframes 0..3 that revokes closure 0 (made
// by version 2) and replays input 2 as version 4.
std::vector<JournaledEdit> RestorationBatch() {
  JournaledEdit replay = Keyframe(2);
  replay.replay = true;
  replay.journal.response = "new ack";
  replay.edit.version = {VersionId(4), VersionId(1), "replay", 44, false, ""};
  replay.edit.node.created_version = VersionId(4);
  replay.restoration.emplace();
  replay.restoration->closure = ClosureId(0);
  replay.restoration->restored_version = VersionId(1);
  replay.restoration->revocations = {
      {ClosureId(0), ClosureState::kRevoked, "operator:a", "false closure"}};
  replay.restoration->reason = "bad";
  replay.restoration->new_head = VersionId(4);
  replay.restoration->at_micros = 77;
  return {replay};
}

class MemoryRestorationTest : public MemoryMapStoreTest {
 protected:
  void SetUp() override {
    MemoryMapStoreTest::SetUp();
    std::vector<JournaledEdit> batch = {Keyframe(0), Keyframe(1), Keyframe(2), Keyframe(3)};
    ClosureRecord closure;
    closure.id = ClosureId(0);
    closure.query = NodeId(2);
    closure.matched = NodeId(0);
    closure.created_version = VersionId(2);
    closure.detector = ClosureDetector::kRankBased;
    batch[2].edit.closure = closure;
    ASSERT_TRUE(store_.Commit(map_, batch).ok());
  }
};

TEST_F(MemoryRestorationTest, InjectedFailureOfARestorationBatchLeavesNothing) {
  store_.FailCommitAfter(0);
  EXPECT_EQ(store_.Commit(map_, RestorationBatch()).code(), absl::StatusCode::kUnavailable);
  auto versions = store_.ListVersions(map_);
  ASSERT_TRUE(versions.ok());
  ASSERT_THAT(*versions, SizeIs(4));
  for (const VersionRecord& version : *versions) EXPECT_FALSE(version.abandoned);
  auto closures = store_.ListClosures(map_);
  ASSERT_TRUE(closures.ok());
  EXPECT_EQ((*closures)[0].state, ClosureState::kAccepted);
  EXPECT_THAT(*store_.ClosureTransitions(map_, ClosureId(0)), SizeIs(1));
  EXPECT_EQ((**store_.FindJournal(map_, "r1", 2)).response, "ack");
  EXPECT_TRUE(store_.ListRestorations(map_)->empty());
  EXPECT_EQ(store_.LoadMap(map_)->head, VersionId(3));

  ASSERT_TRUE(store_.Commit(map_, RestorationBatch()).ok());
  EXPECT_EQ(store_.LoadMap(map_)->head, VersionId(4));
  EXPECT_THAT(*store_.ListRestorations(map_), SizeIs(1));
}

TEST_F(MemoryRestorationTest, RevocationsAreTransitionsAtTheNewHead) {
  ASSERT_TRUE(store_.Commit(map_, RestorationBatch()).ok());
  auto transitions = store_.ClosureTransitions(map_, ClosureId(0));
  ASSERT_TRUE(transitions.ok());
  ASSERT_THAT(*transitions, SizeIs(2));
  const MemoryMapStore::Transition& revoked = (*transitions)[1];
  EXPECT_EQ(revoked.from, ClosureState::kAccepted);
  EXPECT_EQ(revoked.to, ClosureState::kRevoked);
  EXPECT_EQ(revoked.version, VersionId(4));
  EXPECT_EQ(revoked.actor, "operator:a");
  EXPECT_EQ(revoked.reason, "false closure");
  EXPECT_EQ(revoked.at_micros, 77);
}

}  // namespace
}  // namespace loopmap
