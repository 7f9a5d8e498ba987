// The MapStore contract's fixture, shared by its suites (map_store_contract_test.cc:
// maps, commits, reads, closures; map_store_history_contract_test.cc:
// restorations, replays, approvals, deletion): every test runs against every
// implementation (SQLite in memory, SQLite on a temp file, and the in-memory
// fake), so the fake the server tests use behaves like the real store.
// Test-only.
#ifndef LOOPMAP_STORAGE_TESTING_MAP_STORE_CONTRACT_H_
#define LOOPMAP_STORAGE_TESTING_MAP_STORE_CONTRACT_H_

#include <unistd.h>

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "gtest/gtest.h"
#include "storage/map_store.h"
#include "storage/memory/memory_map_store.h"
#include "storage/sqlite/sqlite_map_store.h"

namespace loopmap::contract_testing {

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
inline JournaledEdit Keyframe(int64_t n, const std::string& robot = "r1") {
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

inline GraphPageRequest Page(VersionId version, int limit = 1000) {
  GraphPageRequest request;
  request.version = version;
  request.limit = limit;
  return request;
}

inline ClosureRecord Closure(int64_t id, int64_t query, int64_t matched, ClosureState state) {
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

inline CandidateAudit Audit(int64_t query, int64_t candidate, std::optional<ClosureId> closure) {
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

// Every implementation the contract runs against.
using Stores = ::testing::Types<SqliteInMemory, SqliteOnFile, InMemoryFake>;

}  // namespace loopmap::contract_testing

#endif  // LOOPMAP_STORAGE_TESTING_MAP_STORE_CONTRACT_H_
