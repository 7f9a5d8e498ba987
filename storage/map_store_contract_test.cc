// The MapStore contract: one suite, run against every implementation (SQLite
// in memory, SQLite on a temp file, and the in-memory fake), so the fake the
// server tests use behaves like the real store.
#include <unistd.h>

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
#include "storage/memory/memory_map_store.h"
#include "storage/sqlite/sqlite_map_store.h"

namespace loopmap {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::SizeIs;

struct SqliteInMemory {
  static std::unique_ptr<MapStore> Make() {
    auto store = SqliteMapStore::Open(":memory:", SqliteOptions{});
    EXPECT_TRUE(store.ok()) << store.status();
    return store.ok() ? std::move(*store) : nullptr;
  }
};

struct SqliteOnFile {
  static std::unique_ptr<MapStore> Make() {
    static int counter = 0;
    const std::filesystem::path dir = std::filesystem::path(::testing::TempDir()) /
                                      absl::StrCat("contract_", getpid(), "_", counter++);
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    auto store = SqliteMapStore::Open((dir / "map.db").string(), SqliteOptions{});
    EXPECT_TRUE(store.ok()) << store.status();
    return store.ok() ? std::move(*store) : nullptr;
  }
};

struct InMemoryFake {
  static std::unique_ptr<MapStore> Make() { return std::make_unique<MemoryMapStore>(); }
};

// Keyframe number `n` of robot "r1": node n at version n (parent n - 1), at
// x = n on the line, with an odometry edge from node n - 1.
JournaledEdit Keyframe(int64_t n, const std::string& robot = "r1") {
  JournaledEdit item;
  item.journal = {robot, n, 0.5 * n, absl::StrCat("input ", n), absl::StrCat("ack ", n)};
  KeyframeEdit& edit = item.edit;
  edit.version = {VersionId(n), n > 0 ? VersionId(n - 1) : VersionId(), "keyframe", 1000 + n};
  edit.node.id = NodeId(n);
  edit.node.robot_id = robot;
  edit.node.seq = n;
  edit.node.stamp = 0.5 * n;
  edit.node.T_odom_robot = {1.0 * n, 0.1, 0.01 * n};
  edit.node.T_world_node = {1.0 * n, 0.0, 0.0};
  edit.node.variance = 0.1 * n;
  edit.node.created_version = VersionId(n);
  if (n > 0) {
    edit.odometry_edge =
        GraphEdge{NodeId(n - 1), NodeId(n), EdgeKind::kOdometry, Pose2{1.0, 0.0, 0.0}, 0.1, 0.02};
  }
  edit.descriptors.push_back({NodeId(n), "haar", std::string("\0\1\2", 3) + std::to_string(n)});
  return item;
}

GraphPageRequest Page(VersionId version, int limit = 1000) {
  GraphPageRequest request;
  request.version = version;
  request.limit = limit;
  return request;
}

ClosureRecord Closure(int64_t id, int64_t query, int64_t matched, ClosureState state) {
  ClosureRecord closure;
  closure.id = ClosureId(id);
  closure.query = NodeId(query);
  closure.matched = NodeId(matched);
  closure.state = state;
  closure.evidence.appearance_score = 12.5;
  closure.evidence.distance_m = 0.75;
  closure.evidence.matches = 40;
  closure.evidence.inliers = 31;
  closure.evidence.T_matched_query = {0.2, -0.1, 0.05};
  for (int i = 0; i < 9; ++i) closure.evidence.covariance[i] = 0.01 * (i + 1);
  closure.evidence.method = "ransac_umeyama";
  closure.created_version = VersionId(query);
  closure.detector = "rank_based/haar";
  closure.reason = "31 inliers >= 20";
  return closure;
}

CandidateAudit Audit(int64_t query, int64_t candidate, std::optional<ClosureId> closure) {
  CandidateAudit audit;
  audit.query = NodeId(query);
  audit.candidate = NodeId(candidate);
  audit.stage = closure ? "selection" : "verification";
  audit.outcome = closure ? "accepted" : "rejected";
  audit.reason = closure ? "31 inliers >= 20" : "12 inliers < 20";
  audit.appearance_score = 10.0 + candidate;
  audit.distance_m = 0.5;
  audit.variance_m = 1.5;
  audit.matches = 30;
  audit.inliers = closure ? 31 : 12;
  audit.thresholds = R"({"min_inliers":20})";
  audit.closure = closure;
  return audit;
}

template <typename Factory>
class MapStoreContractTest : public ::testing::Test {
 protected:
  void SetUp() override {
    store_ = Factory::Make();
    ASSERT_NE(store_, nullptr);
    auto map = store_->CreateMap("lab", "{}");
    ASSERT_TRUE(map.ok()) << map.status();
    map_ = map->id;
  }

  void CommitOk(std::vector<JournaledEdit> batch) {
    absl::Status status = store_->Commit(map_, batch);
    ASSERT_TRUE(status.ok()) << status;
  }

  // Commits keyframes 0..count-1, `per_batch` per commit.
  void CommitKeyframes(int count, int per_batch) {
    std::vector<JournaledEdit> batch;
    for (int n = 0; n < count; ++n) {
      batch.push_back(Keyframe(n));
      if (static_cast<int>(batch.size()) == per_batch) {
        CommitOk(batch);
        batch.clear();
      }
    }
    if (!batch.empty()) CommitOk(batch);
  }

  std::unique_ptr<MapStore> store_;
  MapId map_;
};

using Stores = ::testing::Types<SqliteInMemory, SqliteOnFile, InMemoryFake>;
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
  batch[3].edit.version = {VersionId(3), VersionId(2), "keyframe", 2000};
  batch[3].edit.node.id = NodeId(3);
  batch[3].edit.node.created_version = VersionId(3);
  batch[3].edit.descriptors = {{NodeId(3), "orb", "orbdata"}};
  batch[3].edit.loop_edge =
      GraphEdge{NodeId(0), NodeId(3), EdgeKind::kLoop, Pose2{0.1, 0.2, 0.3}, 0.4, 0.05};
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
  EXPECT_EQ(loaded->descriptors[1].kind, "haar");
  EXPECT_EQ(loaded->descriptors[1].data, std::string("\0\1\2", 3) + "1");
  EXPECT_EQ(loaded->descriptors[3].kind, "orb");

  ASSERT_THAT(loaded->closures, SizeIs(1));
  EXPECT_EQ(loaded->closures[0].query, NodeId(3));
  EXPECT_THAT(loaded->last_seq, ElementsAre(std::pair<std::string, int64_t>("r1", 2),
                                            std::pair<std::string, int64_t>("r2", 0)));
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
    if (!page->nodes.empty()) request.after_node = page->nodes.back().id.value();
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
  item.journal = {"operator:alice", 1, 3.0, "reject closure 4", "ok"};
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
  EXPECT_EQ(got.evidence.method, "ransac_umeyama");
  EXPECT_EQ(got.created_version, VersionId(4));
  EXPECT_EQ(got.detector, "rank_based/haar");
  EXPECT_EQ(got.reason, "31 inliers >= 20");

  auto detail = this->store_->GetClosure(this->map_, ClosureId(7));
  ASSERT_TRUE(detail.ok()) << detail.status();
  EXPECT_EQ(detail->closure.id, ClosureId(7));
  ASSERT_THAT(detail->audit, SizeIs(2));  // Only query node 4's candidates.
  const CandidateAudit& accepted = detail->audit[0];
  EXPECT_EQ(accepted.query, NodeId(4));
  EXPECT_EQ(accepted.candidate, NodeId(1));
  EXPECT_EQ(accepted.stage, "selection");
  EXPECT_EQ(accepted.outcome, "accepted");
  EXPECT_EQ(accepted.reason, "31 inliers >= 20");
  EXPECT_DOUBLE_EQ(accepted.appearance_score, 11.0);
  EXPECT_DOUBLE_EQ(accepted.distance_m, 0.5);
  EXPECT_DOUBLE_EQ(accepted.variance_m, 1.5);
  EXPECT_EQ(accepted.matches, 30);
  EXPECT_EQ(accepted.inliers, 31);
  EXPECT_EQ(accepted.thresholds, R"({"min_inliers":20})");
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

}  // namespace
}  // namespace loopmap
