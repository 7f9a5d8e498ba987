// The MapStore contract, part two: a map's history: restorations (versions
// abandoned, closures revoked), replays of journaled inputs, planner states,
// approvals, and deleting a map (the fixture and the stores it runs against:
// storage/testing/map_store_contract.h).
#include <array>
#include <cmath>
#include <filesystem>
#include <memory>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "storage/map_store.h"
#include "storage/testing/map_store_contract.h"
#include "storage/whole_graph_read.h"

namespace loopmap {
namespace {

using contract_testing::Closure;
using contract_testing::Keyframe;
using contract_testing::Page;
using contract_testing::Stores;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::SizeIs;

template <typename Factory>
class MapStoreHistoryContractTest : public contract_testing::MapStoreContractTest<Factory> {};
TYPED_TEST_SUITE(MapStoreHistoryContractTest, Stores);

constexpr char kRestorationReason[] = "closure 0 invalidated by operator";

void CommitRestorationBase(MapStore& store, MapId map) {
  std::vector<JournaledEdit> batch;
  for (int n = 0; n < 6; ++n) batch.push_back(Keyframe(n));
  batch[3].edit.closure = Closure(0, 3, 0, ClosureState::kAccepted);
  batch[3].edit.loop_edge = GraphEdge{NodeId(0), NodeId(3), EdgeKind::kLoop, Pose2{0.1, 0.0, 0.0},
                                      0.2,       0.05,      std::nullopt};
  batch[5].edit.closure = Closure(1, 5, 1, ClosureState::kPending);
  batch[5].edit.pose_updates = {{NodeId(1), Pose2{9.0, 9.0, 0.5}, 0.9}};
  absl::Status status = store.Commit(map, batch);
  ASSERT_TRUE(status.ok()) << status;
}

RestorationRecord Restoration(VersionId new_head = VersionId(7), int replayed = 2) {
  RestorationRecord restoration;
  restoration.closure = ClosureId(0);
  restoration.restored_version = VersionId(2);
  restoration.forced_robot_id = "r1";
  restoration.forced_seq = 3;
  restoration.revocations = {
      {ClosureId(0), ClosureState::kRevoked, "operator:alice", "false closure"},
      {ClosureId(1), ClosureState::kRevoked, "restoration", "made after a false closure"}};
  restoration.actor = "operator:alice";
  restoration.reason = kRestorationReason;
  restoration.replayed_inputs = replayed;
  restoration.new_head = new_head;
  restoration.at_micros = 5000;
  return restoration;
}

// Input `seq` of r1 replayed as `version` (parent `parent`): its node is
// re-created with another pose, descriptor and ack.
JournaledEdit Replayed(int64_t seq, int64_t version, int64_t parent) {
  JournaledEdit item = Keyframe(seq);
  item.replay = true;
  item.journal.response = absl::StrCat("re-ack ", seq);
  item.edit.version = {VersionId(version), VersionId(parent), "replay", 6000 + version, false, ""};
  item.edit.node.created_version = VersionId(version);
  item.edit.node.T_world_node = {seq + 0.5, 1.0, 0.0};
  item.edit.node.variance = 0.01 * seq;
  item.edit.descriptors = {
      {NodeId(seq), DescriptorRecordKind::kHaar, absl::StrCat("replayed ", seq)}};
  return item;
}

std::vector<JournaledEdit> RestorationBatch() {
  std::vector<JournaledEdit> batch = {Replayed(3, 6, 2), Replayed(4, 7, 6)};
  batch[0].restoration = Restoration();
  return batch;
}

TYPED_TEST(MapStoreHistoryContractTest, RestorationAbandonsLaterVersionsAndRevokesClosures) {
  CommitRestorationBase(*this->store_, this->map_);
  this->CommitOk(RestorationBatch());

  auto versions = this->store_->ListVersions(this->map_);
  ASSERT_TRUE(versions.ok()) << versions.status();
  ASSERT_THAT(*versions, SizeIs(8));
  for (const VersionRecord& version : *versions) {
    const int64_t v = version.id.value();
    const bool abandoned = v >= 3 && v <= 5;
    EXPECT_EQ(version.abandoned, abandoned) << "version " << v;
    EXPECT_EQ(version.abandoned_reason, abandoned ? kRestorationReason : "") << "version " << v;
  }
  EXPECT_EQ((*versions)[6].parent, VersionId(2));
  EXPECT_EQ((*versions)[6].cause, "replay");

  auto closures = this->store_->ListClosures(this->map_);
  ASSERT_TRUE(closures.ok()) << closures.status();
  ASSERT_THAT(*closures, SizeIs(2));
  EXPECT_EQ((*closures)[0].state, ClosureState::kRevoked);
  EXPECT_EQ((*closures)[0].reason, "false closure");
  EXPECT_EQ((*closures)[1].state, ClosureState::kRevoked);
  EXPECT_EQ((*closures)[1].reason, "made after a false closure");
  // The evidence is untouched.
  EXPECT_EQ((*closures)[0].evidence.inliers, 31);

  auto loaded = this->store_->LoadMap(this->map_);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  ASSERT_THAT(loaded->closures, SizeIs(2));
  EXPECT_EQ(loaded->closures[0].state, ClosureState::kRevoked);
  EXPECT_EQ(loaded->closures[1].state, ClosureState::kRevoked);
}

TYPED_TEST(MapStoreHistoryContractTest,
           RestorationAbandonsOnlyActiveVersionsKeepingEarlierReasons) {
  CommitRestorationBase(*this->store_, this->map_);
  this->CommitOk(RestorationBatch());
  // A second restoration to version 1: versions 2, 6 and 7 are abandoned now;
  // 3..5 keep the first restoration's reason.
  JournaledEdit second;
  second.restoration = Restoration(VersionId(), 0);
  second.restoration->restored_version = VersionId(1);
  second.restoration->revocations.clear();
  second.restoration->reason = "second thoughts";
  this->CommitOk({second});
  auto versions = this->store_->ListVersions(this->map_);
  ASSERT_TRUE(versions.ok()) << versions.status();
  ASSERT_THAT(*versions, SizeIs(8));
  EXPECT_FALSE((*versions)[1].abandoned);
  EXPECT_EQ((*versions)[2].abandoned_reason, "second thoughts");
  EXPECT_EQ((*versions)[4].abandoned_reason, kRestorationReason);
  EXPECT_EQ((*versions)[7].abandoned_reason, "second thoughts");
  auto loaded = this->store_->LoadMap(this->map_);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_EQ(loaded->head, VersionId(1));
  EXPECT_EQ(loaded->last_version, VersionId(7));
  EXPECT_THAT(loaded->nodes, SizeIs(2));
}

TYPED_TEST(MapStoreHistoryContractTest, ReplayUpdatesTheJournalResponseOnly) {
  CommitRestorationBase(*this->store_, this->map_);
  this->CommitOk(RestorationBatch());
  for (int64_t seq : {3, 4}) {
    auto entry = this->store_->FindJournal(this->map_, "r1", seq);
    ASSERT_TRUE(entry.ok()) << entry.status();
    ASSERT_TRUE(entry->has_value());
    EXPECT_EQ((*entry)->response, absl::StrCat("re-ack ", seq));
    EXPECT_EQ((*entry)->input, absl::StrCat("input ", seq));  // Kept.
  }
  auto untouched = this->store_->FindJournal(this->map_, "r1", 5);
  ASSERT_TRUE(untouched.ok()) << untouched.status();
  ASSERT_TRUE(untouched->has_value());
  EXPECT_EQ((*untouched)->response, "ack 5");
  auto loaded = this->store_->LoadMap(this->map_);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_THAT(loaded->last_seq, ElementsAre(std::pair<std::string, int64_t>("r1", 5)));
}

TYPED_TEST(MapStoreHistoryContractTest, PlannerStateIsKeptWithItsJournalRowAndReplacedByAReplay) {
  PlannerState validating;
  validating.mode = PlannerMode::kActiveValidation;
  validating.distance_since_closure_m = 7.25;
  validating.target = NodeId(1);
  validating.since_target_chosen_m = 1.5;
  PendingValidation& v = validating.validation.emplace();
  v.closure = ClosureId(9);
  v.matched = NodeId(1);
  v.restore_to = VersionId(2);
  v.attempt = 2;
  v.max_attempts = 4;
  v.visit = NodeId(0);
  v.undo_correction = {0.1, -0.2, 0.03};
  v.pre_commit_edges = 17;  // Not kept: it follows from restore_to.
  std::vector<JournaledEdit> batch = {Keyframe(0), Keyframe(1), Keyframe(2)};
  batch[1].journal.planner = validating;
  batch[2].journal.planner = PlannerState{};
  this->CommitOk(batch);

  auto read = [&](int64_t seq) {
    auto entry = this->store_->FindJournal(this->map_, "r1", seq);
    EXPECT_TRUE(entry.ok() && entry->has_value()) << entry.status();
    return entry.ok() && entry->has_value() ? (*entry)->planner : std::nullopt;
  };
  EXPECT_FALSE(read(0).has_value());  // Written without one (as before schema 4).
  std::optional<PlannerState> got = read(1);
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->mode, PlannerMode::kActiveValidation);
  EXPECT_DOUBLE_EQ(got->distance_since_closure_m, 7.25);
  EXPECT_EQ(got->target, NodeId(1));
  EXPECT_DOUBLE_EQ(got->since_target_chosen_m, 1.5);
  ASSERT_TRUE(got->validation.has_value());
  EXPECT_EQ(got->validation->closure, ClosureId(9));
  EXPECT_EQ(got->validation->matched, NodeId(1));
  EXPECT_EQ(got->validation->restore_to, VersionId(2));
  EXPECT_EQ(got->validation->attempt, 2);
  EXPECT_EQ(got->validation->max_attempts, 4);
  EXPECT_EQ(got->validation->visit, NodeId(0));
  EXPECT_EQ(got->validation->undo_correction, (Pose2{0.1, -0.2, 0.03}));
  std::optional<PlannerState> plain = read(2);
  ASSERT_TRUE(plain.has_value());
  EXPECT_EQ(plain->mode, PlannerMode::kPureExploration);
  EXPECT_FALSE(plain->target.has_value() || plain->validation.has_value());

  // A replay replaces the planner with the ack, or removes it with none.
  JournaledEdit again = Keyframe(1);
  again.replay = true;
  again.edit = {};
  again.journal.planner = PlannerState{PlannerMode::kLoopClosing, 3.0, NodeId(0), 0.5, {}};
  JournaledEdit bare = Keyframe(2);
  bare.replay = true;
  bare.edit = {};
  this->CommitOk({again, bare});
  got = read(1);
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->mode, PlannerMode::kLoopClosing);
  EXPECT_FALSE(got->validation.has_value());
  EXPECT_FALSE(read(2).has_value());
}

TYPED_TEST(MapStoreHistoryContractTest, ReplayOfMissingJournalRowIsNotFoundAndChangesNothing) {
  CommitRestorationBase(*this->store_, this->map_);
  std::vector<JournaledEdit> batch = RestorationBatch();
  batch[1].journal.seq = 42;
  absl::Status status = this->store_->Commit(this->map_, batch);
  EXPECT_EQ(status.code(), absl::StatusCode::kNotFound) << status;
  EXPECT_THAT(status.message(), HasSubstr("seq 42"));
  EXPECT_THAT(status.message(), HasSubstr("journal"));

  auto versions = this->store_->ListVersions(this->map_);
  ASSERT_TRUE(versions.ok()) << versions.status();
  ASSERT_THAT(*versions, SizeIs(6));
  for (const VersionRecord& version : *versions) EXPECT_FALSE(version.abandoned);
  auto entry = this->store_->FindJournal(this->map_, "r1", 3);
  ASSERT_TRUE(entry.ok() && entry->has_value());
  EXPECT_EQ((*entry)->response, "ack 3");
  auto missing = this->store_->FindJournal(this->map_, "r1", 42);
  ASSERT_TRUE(missing.ok());
  EXPECT_FALSE(missing->has_value());
  auto restorations = this->store_->ListRestorations(this->map_);
  ASSERT_TRUE(restorations.ok()) << restorations.status();
  EXPECT_TRUE(restorations->empty());
}

TYPED_TEST(MapStoreHistoryContractTest, HeadAndLastVersionAfterRestoration) {
  auto empty = this->store_->LoadMap(this->map_);
  ASSERT_TRUE(empty.ok()) << empty.status();
  EXPECT_FALSE(empty->last_version.valid());

  CommitRestorationBase(*this->store_, this->map_);
  auto before = this->store_->LoadMap(this->map_);
  ASSERT_TRUE(before.ok()) << before.status();
  EXPECT_EQ(before->head, VersionId(5));
  EXPECT_EQ(before->last_version, VersionId(5));

  // A pure restoration: no input, no edit, nothing replayed yet.
  JournaledEdit pure;
  pure.restoration = Restoration(VersionId(), 0);
  this->CommitOk({pure});
  auto restored = this->store_->LoadMap(this->map_);
  ASSERT_TRUE(restored.ok()) << restored.status();
  EXPECT_EQ(restored->head, VersionId(2));
  EXPECT_EQ(restored->last_version, VersionId(5));
  EXPECT_THAT(restored->nodes, SizeIs(3));
  EXPECT_THAT(restored->edges, SizeIs(2));
  EXPECT_THAT(restored->descriptors, SizeIs(3));
  EXPECT_EQ(restored->nodes[1].T_world_node, (Pose2{1.0, 0.0, 0.0}));
  EXPECT_THAT(restored->last_seq, ElementsAre(std::pair<std::string, int64_t>("r1", 5)));

  std::vector<JournaledEdit> replay = {Replayed(3, 6, 2), Replayed(4, 7, 6)};
  this->CommitOk(replay);
  auto after = this->store_->LoadMap(this->map_);
  ASSERT_TRUE(after.ok()) << after.status();
  EXPECT_EQ(after->head, VersionId(7));
  EXPECT_EQ(after->last_version, VersionId(7));
}

TYPED_TEST(MapStoreHistoryContractTest, NewBranchHidesTheAbandonedRowsWhichStayReadable) {
  CommitRestorationBase(*this->store_, this->map_);
  this->CommitOk(RestorationBatch());

  auto expect_new_branch = [](const std::vector<NodeRecord>& nodes,
                              const std::vector<StoredEdge>& edges, const std::string& what) {
    SCOPED_TRACE(what);
    ASSERT_THAT(nodes, SizeIs(5));
    for (int64_t n = 0; n < 5; ++n) EXPECT_EQ(nodes[n].id, NodeId(n));
    EXPECT_EQ(nodes[2].created_version, VersionId(2));
    EXPECT_EQ(nodes[3].created_version, VersionId(6));
    EXPECT_EQ(nodes[4].created_version, VersionId(7));
    EXPECT_EQ(nodes[3].T_world_node, (Pose2{3.5, 1.0, 0.0}));
    EXPECT_EQ(nodes[4].T_world_node, (Pose2{4.5, 1.0, 0.0}));
    EXPECT_DOUBLE_EQ(nodes[4].variance, 0.04);
    // The pose update of abandoned version 5 does not leak.
    EXPECT_EQ(nodes[1].T_world_node, (Pose2{1.0, 0.0, 0.0}));
    EXPECT_DOUBLE_EQ(nodes[1].variance, 0.1);
    // Edges 0, 1 (versions 1, 2), then the replay's new dense ids after the
    // abandoned 2..5 (versions 3 with its loop edge, 4, 5).
    ASSERT_THAT(edges, SizeIs(4));
    EXPECT_EQ(edges[0].edge_id, 0);
    EXPECT_EQ(edges[1].edge_id, 1);
    EXPECT_EQ(edges[2].edge_id, 6);
    EXPECT_EQ(edges[2].created_version, VersionId(6));
    EXPECT_EQ(edges[3].edge_id, 7);
    EXPECT_EQ(edges[3].edge.to, NodeId(4));
    for (const StoredEdge& edge : edges) EXPECT_EQ(edge.edge.kind, EdgeKind::kOdometry);
  };

  auto loaded = this->store_->LoadMap(this->map_);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_EQ(loaded->head, VersionId(7));
  expect_new_branch(loaded->nodes, loaded->edges, "LoadMap");
  ASSERT_THAT(loaded->descriptors, SizeIs(5));
  EXPECT_EQ(loaded->descriptors[3].data, "replayed 3");
  EXPECT_EQ(loaded->descriptors[4].data, "replayed 4");

  for (VersionId version : {VersionId(), VersionId(7)}) {
    auto page = this->store_->ReadGraph(this->map_, Page(version));
    ASSERT_TRUE(page.ok()) << page.status();
    EXPECT_EQ(page->version, VersionId(7));
    expect_new_branch(page->nodes, page->edges,
                      absl::StrCat("ReadGraph at ", version.valid() ? "7" : "head"));
  }
  // Version 6 shows node 3 of the new branch and not node 4 of either.
  auto six = this->store_->ReadGraph(this->map_, Page(VersionId(6)));
  ASSERT_TRUE(six.ok()) << six.status();
  ASSERT_THAT(six->nodes, SizeIs(4));
  EXPECT_EQ(six->nodes[3].created_version, VersionId(6));

  // Abandoned version 4 still reads as it was: the old nodes 3 and 4, its
  // edges, node 1 not yet moved.
  auto old = this->store_->ReadGraph(this->map_, Page(VersionId(4)));
  ASSERT_TRUE(old.ok()) << old.status();
  EXPECT_EQ(old->version, VersionId(4));
  ASSERT_THAT(old->nodes, SizeIs(5));
  EXPECT_EQ(old->nodes[3].created_version, VersionId(3));
  EXPECT_EQ(old->nodes[3].T_world_node, (Pose2{3.0, 0.0, 0.0}));
  EXPECT_EQ(old->nodes[4].created_version, VersionId(4));
  EXPECT_EQ(old->nodes[1].T_world_node, (Pose2{1.0, 0.0, 0.0}));
  ASSERT_THAT(old->edges, SizeIs(5));  // Odometry 0..3 and the loop edge of v3.
  EXPECT_EQ(old->edges[3].edge.kind, EdgeKind::kLoop);
  auto five = this->store_->ReadGraph(this->map_, Page(VersionId(5)));
  ASSERT_TRUE(five.ok()) << five.status();
  ASSERT_THAT(five->nodes, SizeIs(6));
  EXPECT_EQ(five->nodes[1].T_world_node, (Pose2{9.0, 9.0, 0.5}));
}

TYPED_TEST(MapStoreHistoryContractTest, ListRestorationsRoundTripsOldestFirst) {
  auto none = this->store_->ListRestorations(this->map_);
  ASSERT_TRUE(none.ok()) << none.status();
  EXPECT_TRUE(none->empty());
  EXPECT_EQ(this->store_->ListRestorations(MapId(999)).status().code(),
            absl::StatusCode::kNotFound);

  CommitRestorationBase(*this->store_, this->map_);
  this->CommitOk(RestorationBatch());
  JournaledEdit second;
  second.restoration = Restoration(VersionId(), 0);
  second.restoration->closure = ClosureId(1);
  second.restoration->restored_version = VersionId(6);
  second.restoration->forced_robot_id = "r2";
  second.restoration->forced_seq = 11;
  second.restoration->revocations = {
      {ClosureId(1), ClosureState::kRevoked, "operator:bob", "still wrong"}};
  second.restoration->actor = "operator:bob";
  second.restoration->reason = "undo replay";
  second.restoration->at_micros = 7000;
  this->CommitOk({second});

  auto listed = this->store_->ListRestorations(this->map_);
  ASSERT_TRUE(listed.ok()) << listed.status();
  ASSERT_THAT(*listed, SizeIs(2));
  const RestorationRecord expected = Restoration();
  const RestorationRecord& first = (*listed)[0];
  EXPECT_EQ(first.closure, ClosureId(0));
  EXPECT_EQ(first.restored_version, VersionId(2));
  EXPECT_EQ(first.forced_robot_id, "r1");
  EXPECT_EQ(first.forced_seq, 3);
  EXPECT_EQ(first.actor, "operator:alice");
  EXPECT_EQ(first.reason, kRestorationReason);
  EXPECT_EQ(first.replayed_inputs, 2);
  EXPECT_EQ(first.new_head, VersionId(7));
  EXPECT_EQ(first.at_micros, 5000);
  ASSERT_THAT(first.revocations, SizeIs(2));
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(first.revocations[i].closure, expected.revocations[i].closure);
    EXPECT_EQ(first.revocations[i].to, ClosureState::kRevoked);
    EXPECT_EQ(first.revocations[i].actor, expected.revocations[i].actor);
    EXPECT_EQ(first.revocations[i].reason, expected.revocations[i].reason);
  }
  const RestorationRecord& later = (*listed)[1];
  EXPECT_EQ(later.closure, ClosureId(1));
  EXPECT_EQ(later.restored_version, VersionId(6));
  EXPECT_EQ(later.forced_robot_id, "r2");
  EXPECT_EQ(later.forced_seq, 11);
  EXPECT_FALSE(later.new_head.valid());
  EXPECT_EQ(later.replayed_inputs, 0);
  EXPECT_EQ(later.at_micros, 7000);
  ASSERT_THAT(later.revocations, SizeIs(1));
  EXPECT_EQ(later.revocations[0].actor, "operator:bob");
  EXPECT_EQ(later.revocations[0].reason, "still wrong");

  auto loaded = this->store_->LoadMap(this->map_);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_EQ(loaded->head, VersionId(6));
  EXPECT_EQ(loaded->last_version, VersionId(7));
}

TYPED_TEST(MapStoreHistoryContractTest, FailedRestorationBatchLeavesEverythingAsBefore) {
  CommitRestorationBase(*this->store_, this->map_);
  std::vector<JournaledEdit> batch = RestorationBatch();
  // The last item revokes a closure that does not exist.
  JournaledEdit bad = Replayed(5, 8, 7);
  bad.edit.closure_changes = {{ClosureId(99), ClosureState::kRevoked, "validator", "gone"}};
  batch.push_back(bad);
  absl::Status status = this->store_->Commit(this->map_, batch);
  EXPECT_EQ(status.code(), absl::StatusCode::kNotFound) << status;
  EXPECT_THAT(status.message(), HasSubstr("closure 99"));
  EXPECT_THAT(status.message(), HasSubstr("input 2"));

  auto versions = this->store_->ListVersions(this->map_);
  ASSERT_TRUE(versions.ok()) << versions.status();
  ASSERT_THAT(*versions, SizeIs(6));
  for (const VersionRecord& version : *versions) {
    EXPECT_FALSE(version.abandoned) << version.id.value();
    EXPECT_EQ(version.abandoned_reason, "");
  }
  auto closures = this->store_->ListClosures(this->map_);
  ASSERT_TRUE(closures.ok()) << closures.status();
  ASSERT_THAT(*closures, SizeIs(2));
  EXPECT_EQ((*closures)[0].state, ClosureState::kAccepted);
  EXPECT_EQ((*closures)[0].reason, "31 inliers >= 20");
  EXPECT_EQ((*closures)[1].state, ClosureState::kPending);
  auto entry = this->store_->FindJournal(this->map_, "r1", 3);
  ASSERT_TRUE(entry.ok() && entry->has_value());
  EXPECT_EQ((*entry)->response, "ack 3");
  auto restorations = this->store_->ListRestorations(this->map_);
  ASSERT_TRUE(restorations.ok()) << restorations.status();
  EXPECT_TRUE(restorations->empty());
  auto loaded = this->store_->LoadMap(this->map_);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_EQ(loaded->head, VersionId(5));
  EXPECT_EQ(loaded->last_version, VersionId(5));
  EXPECT_THAT(loaded->nodes, SizeIs(6));
  EXPECT_THAT(loaded->edges, SizeIs(6));

  // Without the bad item the batch commits, with edge ids continuing densely.
  this->CommitOk(RestorationBatch());
  auto after = this->store_->LoadMap(this->map_);
  ASSERT_TRUE(after.ok()) << after.status();
  ASSERT_THAT(after->edges, SizeIs(4));
  EXPECT_EQ(after->edges[2].edge_id, 6);
}

TYPED_TEST(MapStoreHistoryContractTest, RestorationOfUnknownClosureOrVersionIsNotFound) {
  CommitRestorationBase(*this->store_, this->map_);
  std::vector<JournaledEdit> batch = RestorationBatch();
  batch[0].restoration->revocations.push_back(
      {ClosureId(42), ClosureState::kRevoked, "restoration", "x"});
  absl::Status status = this->store_->Commit(this->map_, batch);
  EXPECT_EQ(status.code(), absl::StatusCode::kNotFound) << status;
  EXPECT_THAT(status.message(), HasSubstr("closure 42"));

  batch = RestorationBatch();
  batch[0].restoration->restored_version = VersionId(30);
  status = this->store_->Commit(this->map_, batch);
  EXPECT_EQ(status.code(), absl::StatusCode::kNotFound) << status;
  EXPECT_THAT(status.message(), HasSubstr("version 30"));

  auto closures = this->store_->ListClosures(this->map_);
  ASSERT_TRUE(closures.ok());
  EXPECT_EQ((*closures)[0].state, ClosureState::kAccepted);
  auto loaded = this->store_->LoadMap(this->map_);
  ASSERT_TRUE(loaded.ok());
  EXPECT_EQ(loaded->head, VersionId(5));
}

TYPED_TEST(MapStoreHistoryContractTest, MisshapenRestorationIsInvalidArgument) {
  CommitRestorationBase(*this->store_, this->map_);
  std::vector<JournaledEdit> batch = RestorationBatch();
  batch[0].restoration->restored_version = VersionId();
  absl::Status status = this->store_->Commit(this->map_, batch);
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << status;
  EXPECT_THAT(status.message(), HasSubstr("restored_version"));
  batch = RestorationBatch();
  batch[1].edit.closure_changes = {{ClosureId(), ClosureState::kAccepted, "validator", ""}};
  EXPECT_EQ(this->store_->Commit(this->map_, batch).code(), absl::StatusCode::kInvalidArgument);
}

TYPED_TEST(MapStoreHistoryContractTest, ClosureChangesOfAnEditSetStateAndReason) {
  CommitRestorationBase(*this->store_, this->map_);
  JournaledEdit validated = Keyframe(6);
  validated.edit.closure_changes = {
      {ClosureId(1), ClosureState::kAccepted, "validator", "revisit agrees"}};
  this->CommitOk({validated});
  auto detail = this->store_->GetClosure(this->map_, ClosureId(1));
  ASSERT_TRUE(detail.ok()) << detail.status();
  EXPECT_EQ(detail->closure.state, ClosureState::kAccepted);
  EXPECT_EQ(detail->closure.reason, "revisit agrees");
  EXPECT_EQ(detail->closure.created_version, VersionId(5));  // Untouched.
  // Its history: created first, the validator's change last, with who and why.
  ASSERT_GE(detail->transitions.size(), 2u);
  EXPECT_EQ(detail->transitions.front().from, std::nullopt);
  const ClosureTransition& last = detail->transitions.back();
  EXPECT_EQ(last.to, ClosureState::kAccepted);
  EXPECT_EQ(last.actor, "validator");
  EXPECT_EQ(last.reason, "revisit agrees");
  EXPECT_TRUE(last.version.valid());
  EXPECT_GT(last.at_micros, 0);
  auto other = this->store_->GetClosure(this->map_, ClosureId(0));
  ASSERT_TRUE(other.ok());
  EXPECT_EQ(other->closure.state, ClosureState::kAccepted);
  EXPECT_EQ(other->closure.reason, "31 inliers >= 20");
  // Edits' own changes are not restorations.
  auto restorations = this->store_->ListRestorations(this->map_);
  ASSERT_TRUE(restorations.ok());
  EXPECT_TRUE(restorations->empty());
}

// An operator's approval of closure 1 (pending, made by r1's input 5): a
// version with no node, the closure's state change and the approvals row.
JournaledEdit Approval() {
  JournaledEdit item;
  item.edit.version = {VersionId(6), VersionId(5), "closure 1 approved", 6000, false, ""};
  item.edit.closure_changes = {
      {ClosureId(1), ClosureState::kAccepted, "operator:ana", "approved: seen on camera"}};
  item.approval = ApprovalRecord{ClosureId(1),     "r1",         5,   NodeId(1), "operator:ana",
                                 "seen on camera", VersionId(6), 6000};
  return item;
}

TYPED_TEST(MapStoreHistoryContractTest, ApprovalIsStoredWithItsVersionAndNoJournalRow) {
  CommitRestorationBase(*this->store_, this->map_);
  this->CommitOk({Approval()});
  auto approvals = this->store_->ListApprovals(this->map_);
  ASSERT_TRUE(approvals.ok()) << approvals.status();
  ASSERT_EQ(approvals->size(), 1u);
  const ApprovalRecord& approval = (*approvals)[0];
  EXPECT_EQ(approval.closure, ClosureId(1));
  EXPECT_EQ(approval.robot_id, "r1");
  EXPECT_EQ(approval.seq, 5);
  EXPECT_EQ(approval.matched, NodeId(1));
  EXPECT_EQ(approval.actor, "operator:ana");
  EXPECT_EQ(approval.reason, "seen on camera");
  EXPECT_EQ(approval.version, VersionId(6));
  EXPECT_EQ(approval.at_micros, 6000);
  auto detail = this->store_->GetClosure(this->map_, ClosureId(1));
  ASSERT_TRUE(detail.ok()) << detail.status();
  EXPECT_EQ(detail->closure.state, ClosureState::kAccepted);
  EXPECT_EQ(detail->transitions.back().actor, "operator:ana");
  EXPECT_EQ(detail->transitions.back().version, VersionId(6));
  auto loaded = this->store_->LoadMap(this->map_);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_EQ(loaded->head, VersionId(6));
  EXPECT_EQ(loaded->nodes.size(), 6u);
  // No journal row: r1's last input is still 5.
  ASSERT_EQ(loaded->last_seq.size(), 1u);
  EXPECT_EQ(loaded->last_seq[0].second, 5);
  EXPECT_FALSE(this->store_->FindJournal(this->map_, "", 0)->has_value());
}

TYPED_TEST(MapStoreHistoryContractTest, MisshapenApprovalIsInvalidArgumentAndChangesNothing) {
  CommitRestorationBase(*this->store_, this->map_);
  JournaledEdit with_replay = Approval();
  with_replay.replay = true;
  JournaledEdit other_version = Approval();
  other_version.approval->version = VersionId(7);
  JournaledEdit no_closure = Approval();
  no_closure.approval->closure = ClosureId();
  for (const JournaledEdit& item : {with_replay, other_version, no_closure}) {
    absl::Status status = this->store_->Commit(this->map_, std::span(&item, 1));
    EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << status;
    EXPECT_THAT(status.message(), HasSubstr("approval"));
  }
  EXPECT_TRUE(this->store_->ListApprovals(this->map_)->empty());
  EXPECT_EQ(this->store_->LoadMap(this->map_)->head, VersionId(5));
}

TYPED_TEST(MapStoreHistoryContractTest, DeleteMapRemovesEverythingOfItAndNothingElse) {
  CommitRestorationBase(*this->store_, this->map_);
  this->CommitOk({Approval()});
  auto other = this->store_->CreateMap("other", "");
  ASSERT_TRUE(other.ok()) << other.status();
  ASSERT_TRUE(
      this->store_->Commit(other->id, std::vector<JournaledEdit>{Keyframe(0), Keyframe(1)}).ok());
  ASSERT_TRUE(this->store_->DeleteMap(this->map_).ok());
  EXPECT_EQ(this->store_->LoadMap(this->map_).status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(this->store_->ListClosures(this->map_).status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(this->store_->ListApprovals(this->map_).status().code(), absl::StatusCode::kNotFound);
  auto maps = this->store_->ListMaps();
  ASSERT_TRUE(maps.ok());
  ASSERT_EQ(maps->size(), 1u);
  EXPECT_EQ((*maps)[0].name, "other");
  // The other map is whole.
  auto loaded = this->store_->LoadMap(other->id);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_EQ(loaded->nodes.size(), 2u);
  EXPECT_EQ(loaded->edges.size(), 1u);
  // The name is free again, and the new map starts empty.
  auto again = this->store_->CreateMap("lab", "");
  ASSERT_TRUE(again.ok()) << again.status();
  auto fresh = this->store_->LoadMap(again->id);
  ASSERT_TRUE(fresh.ok()) << fresh.status();
  EXPECT_TRUE(fresh->nodes.empty());
  EXPECT_TRUE(fresh->closures.empty());
  EXPECT_TRUE(this->store_->ListRestorations(again->id)->empty());
  EXPECT_TRUE(this->store_->ListVersions(again->id)->empty());
  // Deleting it twice, or a map that never was, is NOT_FOUND.
  EXPECT_EQ(this->store_->DeleteMap(this->map_).code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(this->store_->DeleteMap(MapId(999)).code(), absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace loopmap
