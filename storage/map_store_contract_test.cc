// The MapStore contract: one suite, run against every implementation (SQLite
// in memory, SQLite on a temp file, and the in-memory fake), so the fake the
// server tests use behaves like the real store.
#include <unistd.h>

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
#include "storage/memory/memory_map_store.h"
#include "storage/sqlite/sqlite_map_store.h"
#include "storage/whole_graph_read.h"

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
  item.journal = {robot,       n, 0.5 * n, absl::StrCat("input ", n), absl::StrCat("ack ", n),
                  std::nullopt};
  KeyframeEdit& edit = item.edit;
  edit.version = {
      VersionId(n), n > 0 ? VersionId(n - 1) : VersionId(), "keyframe", 1000 + n, false, ""};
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
        GraphEdge{NodeId(n - 1), NodeId(n), EdgeKind::kOdometry, Pose2{1.0, 0.0, 0.0},
                  0.1,           0.02,      std::nullopt};
  }
  edit.descriptors.push_back(
      {NodeId(n), DescriptorRecordKind::kHaar, std::string("\0\1\2", 3) + std::to_string(n)});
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
  closure.evidence.method = PoseMethod::kPanoramaDepth;
  closure.evidence.method_detail = "31 of 40 inliers, rmse 0.02 m";
  closure.created_version = VersionId(query);
  closure.detector = ClosureDetector::kRankBased;
  closure.reason = "31 inliers >= 20";
  return closure;
}

CandidateAudit Audit(int64_t query, int64_t candidate, std::optional<ClosureId> closure) {
  CandidateAudit audit;
  audit.query = NodeId(query);
  audit.candidate = NodeId(candidate);
  audit.stage = closure ? AuditStage::kSelection : AuditStage::kVerification;
  audit.outcome = closure ? AuditOutcome::kAccepted : AuditOutcome::kRejected;
  audit.reason = closure ? "31 inliers >= 20" : "12 inliers < 20";
  audit.appearance_score = 10.0 + candidate;
  audit.distance_m = 0.5;
  audit.variance_m = 1.5;
  audit.matches = 30;
  audit.inliers = closure ? 31 : 12;
  audit.thresholds = {{"min_inliers", int64_t{20}},
                      {"max_selection_distance_m", 0.5},
                      {"gate_on_both_variances", true}};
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

TYPED_TEST(MapStoreContractTest, RestorationAbandonsLaterVersionsAndRevokesClosures) {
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

TYPED_TEST(MapStoreContractTest, RestorationAbandonsOnlyActiveVersionsKeepingEarlierReasons) {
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

TYPED_TEST(MapStoreContractTest, ReplayUpdatesTheJournalResponseOnly) {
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

TYPED_TEST(MapStoreContractTest, PlannerStateIsKeptWithItsJournalRowAndReplacedByAReplay) {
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

TYPED_TEST(MapStoreContractTest, ReplayOfMissingJournalRowIsNotFoundAndChangesNothing) {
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

TYPED_TEST(MapStoreContractTest, HeadAndLastVersionAfterRestoration) {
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

TYPED_TEST(MapStoreContractTest, NewBranchHidesTheAbandonedRowsWhichStayReadable) {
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

TYPED_TEST(MapStoreContractTest, ListRestorationsRoundTripsOldestFirst) {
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

TYPED_TEST(MapStoreContractTest, FailedRestorationBatchLeavesEverythingAsBefore) {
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

TYPED_TEST(MapStoreContractTest, RestorationOfUnknownClosureOrVersionIsNotFound) {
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

TYPED_TEST(MapStoreContractTest, MisshapenRestorationIsInvalidArgument) {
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

TYPED_TEST(MapStoreContractTest, ClosureChangesOfAnEditSetStateAndReason) {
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

TYPED_TEST(MapStoreContractTest, ApprovalIsStoredWithItsVersionAndNoJournalRow) {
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

TYPED_TEST(MapStoreContractTest, MisshapenApprovalIsInvalidArgumentAndChangesNothing) {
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

TYPED_TEST(MapStoreContractTest, DeleteMapRemovesEverythingOfItAndNothingElse) {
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
