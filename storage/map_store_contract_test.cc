// The MapStore contract, part one: maps, commits and what they leave, graph
// reads and paging, journals, closures and audit (the fixture and the stores
// it runs against: storage/testing/map_store_contract.h).
#include "storage/testing/map_store_contract.h"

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
#include "storage/whole_graph_read.h"

namespace loopmap {
namespace {

using contract_testing::Audit;
using contract_testing::Closure;
using contract_testing::Keyframe;
using contract_testing::MapStoreContractTest;
using contract_testing::Page;
using contract_testing::Stores;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::SizeIs;

TYPED_TEST_SUITE(MapStoreContractTest, Stores);

TYPED_TEST(MapStoreContractTest, CreatedMapsAreListedAndFoundByName) {
  auto second = this->store_->CreateMap("garage", "opts");
  ASSERT_TRUE(second.ok()) << second.status();
  EXPECT_NE(second->id, this->map_);
  EXPECT_EQ(second->options, "opts");

  auto maps = this->store_->ListMaps();
  ASSERT_TRUE(maps.ok()) << maps.status();
  ASSERT_THAT(*maps, SizeIs(2));
  EXPECT_EQ((*maps)[0].name, "lab");
  EXPECT_EQ((*maps)[1].name, "garage");

  auto found = this->store_->GetMap("garage");
  ASSERT_TRUE(found.ok()) << found.status();
  EXPECT_EQ(found->id, second->id);
  EXPECT_EQ(found->options, "opts");
  EXPECT_EQ(found->created_micros, second->created_micros);
}

TYPED_TEST(MapStoreContractTest, DuplicateMapNameIsAlreadyExists) {
  auto again = this->store_->CreateMap("lab", "");
  EXPECT_EQ(again.status().code(), absl::StatusCode::kAlreadyExists);
  EXPECT_THAT(again.status().message(), HasSubstr("\"lab\""));
}

TYPED_TEST(MapStoreContractTest, EmptyMapNameIsInvalidArgument) {
  EXPECT_EQ(this->store_->CreateMap("", "").status().code(), absl::StatusCode::kInvalidArgument);
}

TYPED_TEST(MapStoreContractTest, UnknownMapIsNotFoundEverywhere) {
  auto missing = this->store_->GetMap("attic");
  EXPECT_EQ(missing.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(missing.status().message(), HasSubstr("\"attic\""));

  const MapId unknown(999);
  std::vector<JournaledEdit> batch = {Keyframe(0)};
  absl::Status commit = this->store_->Commit(unknown, batch);
  EXPECT_EQ(commit.code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(commit.message(), HasSubstr("map 999"));
  EXPECT_EQ(this->store_->LoadMap(unknown).status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(this->store_->ReadGraph(unknown, {}).status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(this->store_->ListVersions(unknown).status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(this->store_->ListClosures(unknown).status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(this->store_->FindJournal(unknown, "r1", 0).status().code(),
            absl::StatusCode::kNotFound);
}

TYPED_TEST(MapStoreContractTest, NewMapLoadsEmptyWithoutHead) {
  auto loaded = this->store_->LoadMap(this->map_);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_EQ(loaded->map.name, "lab");
  EXPECT_FALSE(loaded->head.valid());
  EXPECT_TRUE(loaded->nodes.empty());
  EXPECT_TRUE(loaded->edges.empty());
  EXPECT_TRUE(loaded->last_seq.empty());
  auto page = this->store_->ReadGraph(this->map_, {});
  ASSERT_TRUE(page.ok()) << page.status();
  EXPECT_FALSE(page->version.valid());
  EXPECT_TRUE(page->nodes.empty());
}

TYPED_TEST(MapStoreContractTest, CommittedEditsAreReturnedByLoadMap) {
  std::vector<JournaledEdit> batch = {Keyframe(0), Keyframe(1), Keyframe(2)};
  batch.push_back(Keyframe(0, "r2"));
  // r2's node is node 3 at version 3; give it no odometry edge (its first node).
  batch[3].edit.version = {VersionId(3), VersionId(2), "keyframe", 2000, false, ""};
  batch[3].edit.node.id = NodeId(3);
  batch[3].edit.node.created_version = VersionId(3);
  batch[3].edit.descriptors = {{NodeId(3), DescriptorRecordKind::kOrb, "orbdata"}};
  batch[3].edit.loop_edge = GraphEdge{NodeId(0), NodeId(3), EdgeKind::kLoop, Pose2{0.1, 0.2, 0.3},
                                      0.4,       0.05,      std::nullopt};
  batch[3].edit.closure = Closure(0, 3, 0, ClosureState::kAccepted);
  this->CommitOk(batch);

  auto loaded = this->store_->LoadMap(this->map_);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_EQ(loaded->head, VersionId(3));
  ASSERT_THAT(loaded->nodes, SizeIs(4));
  const NodeRecord& node2 = loaded->nodes[2];
  EXPECT_EQ(node2.id, NodeId(2));
  EXPECT_EQ(node2.robot_id, "r1");
  EXPECT_EQ(node2.seq, 2);
  EXPECT_DOUBLE_EQ(node2.stamp, 1.0);
  EXPECT_EQ(node2.T_odom_robot, (Pose2{2.0, 0.1, 0.02}));
  EXPECT_EQ(node2.T_world_node, (Pose2{2.0, 0.0, 0.0}));
  EXPECT_DOUBLE_EQ(node2.variance, 0.2);
  EXPECT_EQ(node2.created_version, VersionId(2));
  EXPECT_EQ(loaded->nodes[3].robot_id, "r2");

  ASSERT_THAT(loaded->edges, SizeIs(3));
  for (size_t i = 0; i < loaded->edges.size(); ++i) {
    EXPECT_EQ(loaded->edges[i].edge_id, static_cast<int64_t>(i));
  }
  EXPECT_EQ(loaded->edges[1].edge.from, NodeId(1));
  EXPECT_EQ(loaded->edges[1].edge.to, NodeId(2));
  EXPECT_EQ(loaded->edges[1].edge.kind, EdgeKind::kOdometry);
  EXPECT_DOUBLE_EQ(loaded->edges[1].edge.theta_sigma, 0.02);
  EXPECT_EQ(loaded->edges[1].created_version, VersionId(2));
  const StoredEdge& loop = loaded->edges[2];
  EXPECT_EQ(loop.edge.kind, EdgeKind::kLoop);
  EXPECT_EQ(loop.edge.T_from_to, (Pose2{0.1, 0.2, 0.3}));
  EXPECT_DOUBLE_EQ(loop.edge.variance, 0.4);

  ASSERT_THAT(loaded->descriptors, SizeIs(4));
  EXPECT_EQ(loaded->descriptors[1].node, NodeId(1));
  EXPECT_EQ(loaded->descriptors[1].kind, DescriptorRecordKind::kHaar);
  EXPECT_EQ(loaded->descriptors[1].data, std::string("\0\1\2", 3) + "1");
  EXPECT_EQ(loaded->descriptors[3].kind, DescriptorRecordKind::kOrb);

  ASSERT_THAT(loaded->closures, SizeIs(1));
  EXPECT_EQ(loaded->closures[0].query, NodeId(3));
  EXPECT_THAT(loaded->last_seq, ElementsAre(std::pair<std::string, int64_t>("r1", 2),
                                            std::pair<std::string, int64_t>("r2", 0)));
}

// A keyframe that closed two loops at once (additional_loops): both closures
// and both loop edges are stored, in order, and come back from LoadMap.
TYPED_TEST(MapStoreContractTest, AdditionalLoopsAreStoredWithTheirClosures) {
  std::vector<JournaledEdit> batch = {Keyframe(0), Keyframe(1), Keyframe(2)};
  KeyframeEdit& edit = batch[2].edit;
  edit.loop_edge =
      GraphEdge{NodeId(0), NodeId(2), EdgeKind::kLoop, Pose2{0.1, 0, 0}, 0.4, 0.05, std::nullopt};
  edit.closure = Closure(1, 2, 0, ClosureState::kAccepted);
  AdditionalLoop more;
  more.closure = Closure(2, 2, 1, ClosureState::kAccepted);
  more.closure.created_version = edit.version.id;
  more.edge =
      GraphEdge{NodeId(1), NodeId(2), EdgeKind::kLoop, Pose2{0.9, 0, 0}, 0.3, 0.04, std::nullopt};
  edit.additional_loops.push_back(more);
  this->CommitOk(batch);

  auto loaded = this->store_->LoadMap(this->map_);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  ASSERT_THAT(loaded->edges, SizeIs(4));
  EXPECT_EQ(loaded->edges[2].edge.from, NodeId(0));
  EXPECT_EQ(loaded->edges[3].edge.from, NodeId(1));
  EXPECT_EQ(loaded->edges[3].edge.T_from_to, (Pose2{0.9, 0, 0}));
  EXPECT_DOUBLE_EQ(loaded->edges[3].edge.variance, 0.3);
  ASSERT_THAT(loaded->closures, SizeIs(2));
  EXPECT_EQ(loaded->closures[1].id, ClosureId(2));
  EXPECT_EQ(loaded->closures[1].matched, NodeId(1));
  EXPECT_EQ(loaded->closures[1].state, ClosureState::kAccepted);

  // Additional loops beside a closure that is not accepted are misshapen,
  // and the NaN check names them.
  JournaledEdit pending = Keyframe(3);
  pending.edit.closure = Closure(3, 3, 0, ClosureState::kPending);
  pending.edit.closure->created_version = pending.edit.version.id;
  more.closure = Closure(4, 3, 1, ClosureState::kAccepted);
  more.closure.created_version = pending.edit.version.id;
  more.edge.to = NodeId(3);
  pending.edit.additional_loops = {more};
  absl::Status status = this->store_->Commit(this->map_, {&pending, 1});
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), HasSubstr("additional loops"));
  JournaledEdit nan = Keyframe(3);
  nan.edit.closure = Closure(3, 3, 0, ClosureState::kAccepted);
  nan.edit.closure->created_version = nan.edit.version.id;
  more.edge.variance = std::nan("");
  nan.edit.additional_loops = {more};
  status = this->store_->Commit(this->map_, {&nan, 1});
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), HasSubstr("additional_loops[0]"));
  ASSERT_THAT(this->store_->LoadMap(this->map_)->closures, SizeIs(2));  // Nothing changed.
}

// An edge's stated information (a robot's covariance, an imported file's)
// is stored bit for bit; an edge without one reads back without one; a NaN
// in it is refused, named, and changes nothing.
TYPED_TEST(MapStoreContractTest, StatedInformationIsStoredAndReadBack) {
  std::vector<JournaledEdit> batch = {Keyframe(0), Keyframe(1), Keyframe(2)};
  const std::array<double, 6> information = {44.72, -0.1, 0.3, 12.5, 1e-7, 4000.0 / 3.0};
  batch[2].edit.odometry_edge->information = information;
  this->CommitOk(batch);
  auto loaded = this->store_->LoadMap(this->map_);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  ASSERT_THAT(loaded->edges, SizeIs(2));
  EXPECT_FALSE(loaded->edges[0].edge.information.has_value());
  ASSERT_TRUE(loaded->edges[1].edge.information.has_value());
  EXPECT_EQ(*loaded->edges[1].edge.information, information);
  auto page = this->store_->ReadGraph(this->map_, Page(VersionId(2)));
  ASSERT_TRUE(page.ok()) << page.status();
  ASSERT_THAT(page->edges, SizeIs(2));
  EXPECT_EQ(page->edges[1].edge.information, information);

  JournaledEdit nan = Keyframe(3);
  nan.edit.odometry_edge->information = information;
  (*nan.edit.odometry_edge->information)[4] = std::nan("");
  absl::Status status = this->store_->Commit(this->map_, {&nan, 1});
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), HasSubstr("odometry_edge.information"));
  EXPECT_THAT(this->store_->LoadMap(this->map_)->edges, SizeIs(2));  // Nothing changed.
}

TYPED_TEST(MapStoreContractTest, GraphAtOldVersionShowsOldPoses) {
  this->CommitKeyframes(3, 3);
  JournaledEdit relax = Keyframe(3);
  relax.edit.pose_updates = {{NodeId(1), Pose2{1.5, 0.5, 0.1}, 0.05},
                             {NodeId(3), Pose2{3.5, 0.5, 0.2}, 0.06}};
  this->CommitOk({relax});

  auto old_page = this->store_->ReadGraph(this->map_, Page(VersionId(2)));
  ASSERT_TRUE(old_page.ok()) << old_page.status();
  EXPECT_EQ(old_page->version, VersionId(2));
  ASSERT_THAT(old_page->nodes, SizeIs(3));  // Node 3 does not exist yet.
  EXPECT_EQ(old_page->nodes[1].T_world_node, (Pose2{1.0, 0.0, 0.0}));
  EXPECT_DOUBLE_EQ(old_page->nodes[1].variance, 0.1);
  EXPECT_THAT(old_page->edges, SizeIs(2));

  auto head = this->store_->ReadGraph(this->map_, {});
  ASSERT_TRUE(head.ok()) << head.status();
  EXPECT_EQ(head->version, VersionId(3));
  ASSERT_THAT(head->nodes, SizeIs(4));
  EXPECT_EQ(head->nodes[1].T_world_node, (Pose2{1.5, 0.5, 0.1}));
  EXPECT_DOUBLE_EQ(head->nodes[1].variance, 0.05);
  // An update of the edit's own node supersedes its creation pose.
  EXPECT_EQ(head->nodes[3].T_world_node, (Pose2{3.5, 0.5, 0.2}));
  EXPECT_EQ(head->nodes[0].T_world_node, (Pose2{0.0, 0.0, 0.0}));

  auto loaded = this->store_->LoadMap(this->map_);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_EQ(loaded->nodes[1].T_world_node, (Pose2{1.5, 0.5, 0.1}));
}

TYPED_TEST(MapStoreContractTest, WholeGraphReadsEveryPageAtOneVersion) {
  constexpr int kNodes = 23;
  this->CommitKeyframes(kNodes, 5);
  auto whole = ReadWholeGraph(*this->store_, this->map_, VersionId(), {.page_size = 4});
  ASSERT_TRUE(whole.ok()) << whole.status();
  EXPECT_EQ(whole->version, VersionId(kNodes - 1));
  ASSERT_THAT(whole->nodes, SizeIs(kNodes));
  ASSERT_THAT(whole->edges, SizeIs(kNodes - 1));
  for (int i = 0; i < kNodes; ++i) EXPECT_EQ(whole->nodes[i].id, NodeId(i));
  EXPECT_FALSE(whole->more_nodes || whole->more_edges);

  auto nodes_only = ReadWholeGraph(*this->store_, this->map_, VersionId(10),
                                   {.page_size = 3, .with_edges = false});
  ASSERT_TRUE(nodes_only.ok()) << nodes_only.status();
  EXPECT_EQ(nodes_only->version, VersionId(10));
  EXPECT_THAT(nodes_only->nodes, SizeIs(11));
  EXPECT_THAT(nodes_only->edges, SizeIs(0));

  EXPECT_EQ(
      ReadWholeGraph(*this->store_, this->map_, VersionId(), {.page_size = 0}).status().code(),
      absl::StatusCode::kInvalidArgument);
}

TYPED_TEST(MapStoreContractTest, UnknownVersionIsNotFound) {
  this->CommitKeyframes(2, 2);
  auto page = this->store_->ReadGraph(this->map_, Page(VersionId(7)));
  EXPECT_EQ(page.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(page.status().message(), HasSubstr("version 7"));
}

TYPED_TEST(MapStoreContractTest, NonPositivePageLimitIsInvalidArgument) {
  EXPECT_EQ(this->store_->ReadGraph(this->map_, Page(VersionId(), 0)).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TYPED_TEST(MapStoreContractTest, PagingReturnsEveryNodeAndEdgeExactlyOnce) {
  constexpr int kNodes = 53;
  this->CommitKeyframes(kNodes, 10);
  std::multiset<int64_t> nodes;
  std::multiset<int64_t> edges;
  GraphPageRequest request = Page(VersionId(), 7);
  bool more_nodes = true, more_edges = true;
  int pages = 0;
  while (more_nodes || more_edges) {
    auto page = this->store_->ReadGraph(this->map_, request);
    ASSERT_TRUE(page.ok()) << page.status();
    ASSERT_LE(page->nodes.size(), 7u);
    ASSERT_LE(page->edges.size(), 7u);
    for (const NodeRecord& node : page->nodes) nodes.insert(node.id.value());
    for (const StoredEdge& edge : page->edges) edges.insert(edge.edge_id);
    if (!page->nodes.empty()) request.after_node = page->nodes.back().id;
    if (!page->edges.empty()) request.after_edge = page->edges.back().edge_id;
    more_nodes = page->more_nodes;
    more_edges = page->more_edges;
    ASSERT_LT(++pages, 100) << "paging does not terminate";
  }
  EXPECT_EQ(pages, 8);  // ceil(53 / 7).
  ASSERT_EQ(nodes.size(), static_cast<size_t>(kNodes));
  EXPECT_EQ(std::set<int64_t>(nodes.begin(), nodes.end()).size(), nodes.size());
  EXPECT_EQ(*nodes.begin(), 0);
  EXPECT_EQ(*nodes.rbegin(), kNodes - 1);
  ASSERT_EQ(edges.size(), static_cast<size_t>(kNodes - 1));
  EXPECT_EQ(std::set<int64_t>(edges.begin(), edges.end()).size(), edges.size());
}

TYPED_TEST(MapStoreContractTest, FailedCommitLeavesNothing) {
  this->CommitKeyframes(1, 1);
  // The second item reuses robot r1's seq 0: the journal's UNIQUE key.
  JournaledEdit duplicate = Keyframe(2);
  duplicate.journal.seq = 0;
  std::vector<JournaledEdit> batch = {Keyframe(1), duplicate};
  absl::Status status = this->store_->Commit(this->map_, batch);
  ASSERT_FALSE(status.ok());
  EXPECT_EQ(status.code(), absl::StatusCode::kInternal) << status;
  EXPECT_THAT(status.message(), HasSubstr("map " + std::to_string(this->map_.value())));
  EXPECT_THAT(status.message(), HasSubstr("seq 0"));

  auto journal = this->store_->FindJournal(this->map_, "r1", 1);
  ASSERT_TRUE(journal.ok()) << journal.status();
  EXPECT_FALSE(journal->has_value()) << "first item of a failed batch is visible";
  auto loaded = this->store_->LoadMap(this->map_);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_EQ(loaded->head, VersionId(0));
  EXPECT_THAT(loaded->nodes, SizeIs(1));
  EXPECT_THAT(loaded->edges, SizeIs(0));
  EXPECT_THAT(loaded->descriptors, SizeIs(1));
  auto versions = this->store_->ListVersions(this->map_);
  ASSERT_TRUE(versions.ok());
  EXPECT_THAT(*versions, SizeIs(1));

  // The store is still usable and edge ids continue densely.
  this->CommitOk({Keyframe(1)});
  auto after = this->store_->LoadMap(this->map_);
  ASSERT_TRUE(after.ok());
  ASSERT_THAT(after->edges, SizeIs(1));
  EXPECT_EQ(after->edges[0].edge_id, 0);
}

TYPED_TEST(MapStoreContractTest, DuplicateInsideOneBatchLeavesNothing) {
  JournaledEdit twin = Keyframe(1);
  twin.journal.seq = 0;
  std::vector<JournaledEdit> batch = {Keyframe(0), twin};
  EXPECT_EQ(this->store_->Commit(this->map_, batch).code(), absl::StatusCode::kInternal);
  auto loaded = this->store_->LoadMap(this->map_);
  ASSERT_TRUE(loaded.ok());
  EXPECT_FALSE(loaded->head.valid());
  EXPECT_TRUE(loaded->nodes.empty());
  EXPECT_TRUE(loaded->last_seq.empty());
}

TYPED_TEST(MapStoreContractTest, ReusedVersionIdIsRejected) {
  this->CommitKeyframes(1, 1);
  JournaledEdit item = Keyframe(1);
  item.edit.version.id = VersionId(0);
  item.edit.node.created_version = VersionId(0);
  EXPECT_EQ(this->store_->Commit(this->map_, {&item, 1}).code(), absl::StatusCode::kInternal);
}

TYPED_TEST(MapStoreContractTest, NodeOfUnknownVersionIsRejected) {
  JournaledEdit item = Keyframe(0);
  item.edit.node.created_version = VersionId(5);
  absl::Status status = this->store_->Commit(this->map_, {&item, 1});
  EXPECT_EQ(status.code(), absl::StatusCode::kInternal) << status;
  EXPECT_THAT(status.message(), HasSubstr("node 0"));
}

TYPED_TEST(MapStoreContractTest, MisshapenEditIsInvalidArgument) {
  JournaledEdit no_version = Keyframe(0);
  no_version.edit.version.id = VersionId();
  EXPECT_EQ(this->store_->Commit(this->map_, {&no_version, 1}).code(),
            absl::StatusCode::kInvalidArgument);
  JournaledEdit nan = Keyframe(0);
  nan.edit.node.T_odom_robot.theta = std::nan("");
  absl::Status status = this->store_->Commit(this->map_, {&nan, 1});
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(status.message(), HasSubstr("T_odom_robot"));
}

TYPED_TEST(MapStoreContractTest, JournalOnlyEntryIsStored) {
  JournaledEdit item;
  item.journal = {"operator:alice", 1, 3.0, "reject closure 4", "ok", std::nullopt};
  this->CommitOk({item});
  auto entry = this->store_->FindJournal(this->map_, "operator:alice", 1);
  ASSERT_TRUE(entry.ok()) << entry.status();
  ASSERT_TRUE(entry->has_value());
  EXPECT_EQ((*entry)->response, "ok");
  auto loaded = this->store_->LoadMap(this->map_);
  ASSERT_TRUE(loaded.ok());
  EXPECT_FALSE(loaded->head.valid());
}

TYPED_TEST(MapStoreContractTest, EmptyBatchChangesNothing) {
  EXPECT_TRUE(this->store_->Commit(this->map_, {}).ok());
  auto versions = this->store_->ListVersions(this->map_);
  ASSERT_TRUE(versions.ok());
  EXPECT_TRUE(versions->empty());
}

TYPED_TEST(MapStoreContractTest, FindJournalReturnsTheStoredResponse) {
  JournaledEdit item = Keyframe(0);
  item.journal.input = std::string("in\0put", 6);
  item.journal.response = std::string("\0ack", 4);
  this->CommitOk({item});
  auto entry = this->store_->FindJournal(this->map_, "r1", 0);
  ASSERT_TRUE(entry.ok()) << entry.status();
  ASSERT_TRUE(entry->has_value());
  EXPECT_EQ((*entry)->robot_id, "r1");
  EXPECT_EQ((*entry)->seq, 0);
  EXPECT_DOUBLE_EQ((*entry)->stamp, 0.0);
  EXPECT_EQ((*entry)->input, std::string("in\0put", 6));
  EXPECT_EQ((*entry)->response, std::string("\0ack", 4));
  auto other_robot = this->store_->FindJournal(this->map_, "r2", 0);
  ASSERT_TRUE(other_robot.ok());
  EXPECT_FALSE(other_robot->has_value());
}

TYPED_TEST(MapStoreContractTest, ListVersionsReturnsEveryVersionWithParentAndCause) {
  this->CommitKeyframes(3, 2);
  auto versions = this->store_->ListVersions(this->map_);
  ASSERT_TRUE(versions.ok()) << versions.status();
  ASSERT_THAT(*versions, SizeIs(3));
  EXPECT_FALSE((*versions)[0].parent.valid());
  EXPECT_EQ((*versions)[2].id, VersionId(2));
  EXPECT_EQ((*versions)[2].parent, VersionId(1));
  EXPECT_EQ((*versions)[2].cause, "keyframe");
  EXPECT_EQ((*versions)[2].created_micros, 1002);
}

TYPED_TEST(MapStoreContractTest, ClosuresAndAuditRoundTrip) {
  this->CommitKeyframes(4, 4);
  JournaledEdit item = Keyframe(4);
  const ClosureRecord closure = Closure(7, 4, 1, ClosureState::kPending);
  item.edit.closure = closure;
  item.edit.audit = {Audit(4, 1, ClosureId(7)), Audit(4, 2, std::nullopt)};
  JournaledEdit other = Keyframe(5);
  other.edit.audit = {Audit(5, 3, std::nullopt)};
  this->CommitOk({item, other});

  auto listed = this->store_->ListClosures(this->map_);
  ASSERT_TRUE(listed.ok()) << listed.status();
  ASSERT_THAT(*listed, SizeIs(1));
  const ClosureRecord& got = (*listed)[0];
  EXPECT_EQ(got.id, ClosureId(7));
  EXPECT_EQ(got.query, NodeId(4));
  EXPECT_EQ(got.matched, NodeId(1));
  EXPECT_EQ(got.state, ClosureState::kPending);
  EXPECT_DOUBLE_EQ(got.evidence.appearance_score, 12.5);
  EXPECT_DOUBLE_EQ(got.evidence.distance_m, 0.75);
  EXPECT_EQ(got.evidence.matches, 40);
  EXPECT_EQ(got.evidence.inliers, 31);
  EXPECT_EQ(got.evidence.T_matched_query, closure.evidence.T_matched_query);
  EXPECT_EQ(got.evidence.covariance, closure.evidence.covariance);
  EXPECT_EQ(got.evidence.method, PoseMethod::kPanoramaDepth);
  EXPECT_EQ(got.evidence.method_detail, "31 of 40 inliers, rmse 0.02 m");
  EXPECT_EQ(got.created_version, VersionId(4));
  EXPECT_EQ(got.detector, ClosureDetector::kRankBased);
  EXPECT_EQ(got.reason, "31 inliers >= 20");

  auto detail = this->store_->GetClosure(this->map_, ClosureId(7));
  ASSERT_TRUE(detail.ok()) << detail.status();
  EXPECT_EQ(detail->closure.id, ClosureId(7));
  ASSERT_THAT(detail->audit, SizeIs(2));  // Only query node 4's candidates.
  const CandidateAudit& accepted = detail->audit[0];
  EXPECT_EQ(accepted.query, NodeId(4));
  EXPECT_EQ(accepted.candidate, NodeId(1));
  EXPECT_EQ(accepted.stage, AuditStage::kSelection);
  EXPECT_EQ(accepted.outcome, AuditOutcome::kAccepted);
  EXPECT_EQ(accepted.reason, "31 inliers >= 20");
  EXPECT_DOUBLE_EQ(accepted.appearance_score, 11.0);
  EXPECT_DOUBLE_EQ(accepted.distance_m, 0.5);
  EXPECT_DOUBLE_EQ(accepted.variance_m, 1.5);
  EXPECT_EQ(accepted.matches, 30);
  EXPECT_EQ(accepted.inliers, 31);
  EXPECT_EQ(accepted.thresholds, Audit(4, 1, ClosureId(7)).thresholds);
  EXPECT_EQ(accepted.closure, ClosureId(7));
  EXPECT_EQ(detail->audit[1].candidate, NodeId(2));
  EXPECT_EQ(detail->audit[1].closure, std::nullopt);

  auto missing = this->store_->GetClosure(this->map_, ClosureId(8));
  EXPECT_EQ(missing.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(missing.status().message(), HasSubstr("closure 8"));
}

TYPED_TEST(MapStoreContractTest, LaterEditChangesClosureState) {
  this->CommitKeyframes(3, 3);
  JournaledEdit proposed = Keyframe(3);
  proposed.edit.closure = Closure(0, 3, 0, ClosureState::kPending);
  this->CommitOk({proposed});
  JournaledEdit validated = Keyframe(4);
  validated.edit.closure = Closure(0, 3, 0, ClosureState::kAccepted);
  validated.edit.closure->reason = "validated by revisit";
  this->CommitOk({validated});
  auto detail = this->store_->GetClosure(this->map_, ClosureId(0));
  ASSERT_TRUE(detail.ok()) << detail.status();
  EXPECT_EQ(detail->closure.state, ClosureState::kAccepted);
  EXPECT_EQ(detail->closure.reason, "validated by revisit");
  auto listed = this->store_->ListClosures(this->map_);
  ASSERT_TRUE(listed.ok());
  EXPECT_THAT(*listed, SizeIs(1));
}

TYPED_TEST(MapStoreContractTest, CommitsToDifferentMapsRunConcurrently) {
  auto other = this->store_->CreateMap("garage", "");
  ASSERT_TRUE(other.ok());
  constexpr int kPerMap = 40;
  auto writer = [&](MapId map) {
    for (int n = 0; n < kPerMap; ++n) {
      std::vector<JournaledEdit> batch = {Keyframe(n)};
      EXPECT_TRUE(this->store_->Commit(map, batch).ok());
      EXPECT_TRUE(this->store_->ReadGraph(map, {}).ok());
    }
  };
  std::thread a(writer, this->map_);
  std::thread b(writer, other->id);
  a.join();
  b.join();
  for (MapId map : {this->map_, other->id}) {
    auto loaded = this->store_->LoadMap(map);
    ASSERT_TRUE(loaded.ok()) << loaded.status();
    EXPECT_THAT(loaded->nodes, SizeIs(kPerMap));
    EXPECT_EQ(loaded->head, VersionId(kPerMap - 1));
  }
}

// --- Restorations (paper §5.3) ----------------------------------------------
//
// The scenario: keyframes 0..5 (versions 0..5). Closure 0 (accepted, query
// node 3) is made by version 3, closure 1 (pending, query node 5) by version 5,
// which also moves node 1 (a relaxation). Restoring to version 2 abandons
// versions 3..5 and revokes both closures; inputs 3 and 4 are replayed as
// versions 6 and 7, re-creating nodes 3 and 4 with other poses.

}  // namespace
}  // namespace loopmap
