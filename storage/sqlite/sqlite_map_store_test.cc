// SQLite-specific behaviour of SqliteMapStore: schema migrations, durability
// settings, persistence across reopen, and how corrupt or locked files surface.
#include "storage/sqlite/sqlite_map_store.h"

#include <sqlite3.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "storage/sqlite/embedded_migrations.h"
#include "storage/sqlite/schema_migrator.h"
#include "storage/sqlite/sqlite_connection.h"

namespace loopmap {
namespace {

using ::testing::HasSubstr;
using ::testing::SizeIs;

// What Open() migrates every database to: the newest embedded migration.
std::string LatestSchemaVersion() {
  return std::to_string(sqlite_internal::EmbeddedMigrations().back().version);
}

// A raw SQLite connection to poke at the file behind the store's back.
class RawDb {
 public:
  explicit RawDb(const std::string& path) {
    EXPECT_EQ(sqlite3_open(path.c_str(), &db_), SQLITE_OK);
    sqlite3_busy_timeout(db_, 2000);
  }
  ~RawDb() { sqlite3_close(db_); }
  void Exec(const std::string& sql) {
    char* error = nullptr;
    ASSERT_EQ(sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &error), SQLITE_OK)
        << sql << ": " << (error ? error : "");
    sqlite3_free(error);
  }
  std::string Text(const std::string& sql) {
    sqlite3_stmt* stmt = nullptr;
    EXPECT_EQ(sqlite3_prepare_v2(db_, sql.c_str(), -1, &stmt, nullptr), SQLITE_OK) << sql;
    std::string value = "<no row>";
    if (sqlite3_step(stmt) == SQLITE_ROW) {
      const unsigned char* text = sqlite3_column_text(stmt, 0);
      value = text ? reinterpret_cast<const char*>(text) : "NULL";
    }
    sqlite3_finalize(stmt);
    return value;
  }

 private:
  sqlite3* db_ = nullptr;
};

class SqliteMapStoreTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::path(::testing::TempDir()) /
           absl::StrCat("sqlite_store_", getpid(), "_",
                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
    path_ = (dir_ / "map.db").string();
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::unique_ptr<SqliteMapStore> OpenOrDie(SqliteOptions options = {}) {
    auto store = SqliteMapStore::Open(path_, options);
    EXPECT_TRUE(store.ok()) << store.status();
    return store.ok() ? std::move(*store) : nullptr;
  }

  // A database as a loopmapd of schema `version` left it: the first
  // `version` migrations, then `rows` (SQL).
  void CreateOldDatabase(size_t version, const std::string& rows) {
    auto db =
        sqlite_internal::Connection::Open(path_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, 1000);
    ASSERT_TRUE(db.ok()) << db.status();
    ASSERT_TRUE(
        sqlite_internal::MigrateSchema(**db, sqlite_internal::EmbeddedMigrations().first(version))
            .ok());
    ASSERT_EQ(*(*db)->QueryInt64("PRAGMA user_version"), static_cast<int64_t>(version));
    ASSERT_TRUE((*db)->Exec(rows).ok()) << rows;
  }

  std::filesystem::path dir_;
  std::string path_;
};

GraphEdge OdometryEdge(int64_t from, int64_t to) {
  GraphEdge edge;
  edge.from = NodeId(from);
  edge.to = NodeId(to);
  return edge;
}

GraphPageRequest Page(VersionId version, std::optional<int64_t> after_edge = std::nullopt) {
  GraphPageRequest request;
  request.version = version;
  request.after_edge = after_edge;
  return request;
}

JournaledEdit Keyframe(int64_t n) {
  JournaledEdit item;
  item.journal = {"r1", n, 0.1 * n, "in", "ack", std::nullopt};
  item.edit.version = {
      VersionId(n), n > 0 ? VersionId(n - 1) : VersionId(), "keyframe", n, false, ""};
  item.edit.node.id = NodeId(n);
  item.edit.node.robot_id = "r1";
  item.edit.node.seq = n;
  item.edit.node.T_world_node = {1.0 * n, 0.0, 0.0};
  item.edit.node.created_version = VersionId(n);
  if (n > 0) item.edit.odometry_edge = OdometryEdge(n - 1, n);
  return item;
}

ClosureRecord Closure(int64_t id, int64_t query, ClosureState state) {
  ClosureRecord closure;
  closure.id = ClosureId(id);
  closure.query = NodeId(query);
  closure.matched = NodeId(0);
  closure.state = state;
  closure.created_version = VersionId(query);
  closure.detector = ClosureDetector::kRankBased;
  closure.reason = ClosureStateName(state);
  return closure;
}

TEST(SqliteMapStoreMemoryTest, MigrationsSetUserVersionOnInMemoryDatabase) {
  auto store = SqliteMapStore::Open(":memory:", {});
  ASSERT_TRUE(store.ok()) << store.status();
  auto db = sqlite_internal::Connection::Open(":memory:", SQLITE_OPEN_READWRITE, 100);
  ASSERT_TRUE(db.ok());
  ASSERT_TRUE(sqlite_internal::MigrateSchema(**db, sqlite_internal::EmbeddedMigrations()).ok());
  auto version = (*db)->QueryInt64("PRAGMA user_version");
  ASSERT_TRUE(version.ok());
  EXPECT_EQ(*version, static_cast<int64_t>(sqlite_internal::EmbeddedMigrations().size()));
  EXPECT_GE(*version, 1);
  auto tables = (*db)->QueryInt64(
      "SELECT COUNT(*) FROM sqlite_schema WHERE type = 'table' AND name IN ('maps', 'journal', "
      "'nodes', 'node_poses', 'edges', 'descriptors', 'closures', 'closure_transitions', "
      "'candidate_audit', 'map_versions')");
  ASSERT_TRUE(tables.ok());
  EXPECT_EQ(*tables, 10);
}

TEST(SqliteMapStoreMemoryTest, EmbeddedMigrationsAreNumberedFromOne) {
  auto migrations = sqlite_internal::EmbeddedMigrations();
  ASSERT_FALSE(migrations.empty());
  EXPECT_STREQ(migrations[0].name, "0001_initial.sql");
  EXPECT_THAT(std::string(migrations[0].sql), HasSubstr("CREATE TABLE node_poses"));
  for (size_t i = 0; i < migrations.size(); ++i) EXPECT_EQ(migrations[i].version, int(i) + 1);
}

TEST(SqliteMapStoreMemoryTest, FailedMigrationLeavesThePreviousVersion) {
  auto db = sqlite_internal::Connection::Open(":memory:", SQLITE_OPEN_READWRITE, 100);
  ASSERT_TRUE(db.ok());
  const sqlite_internal::Migration migrations[] = {
      {1, "0001_a.sql", "CREATE TABLE a (x INTEGER);"},
      {2, "0002_b.sql", "CREATE TABLE b (y INTEGER); CREATE TABLE broken (;"},
  };
  absl::Status status = sqlite_internal::MigrateSchema(**db, migrations);
  EXPECT_EQ(status.code(), absl::StatusCode::kInternal) << status;
  EXPECT_THAT(status.message(), HasSubstr("0002_b.sql"));
  EXPECT_EQ(*(*db)->QueryInt64("PRAGMA user_version"), 1);
  EXPECT_EQ(*(*db)->QueryInt64("SELECT COUNT(*) FROM sqlite_schema WHERE name = 'a'"), 1);
  EXPECT_EQ(*(*db)->QueryInt64("SELECT COUNT(*) FROM sqlite_schema WHERE name = 'b'"), 0);
}

TEST(SqliteMapStoreMemoryTest, InvalidOptionsAreRejected) {
  SqliteOptions options;
  options.busy_timeout_ms = -1;
  EXPECT_EQ(SqliteMapStore::Open(":memory:", options).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST_F(SqliteMapStoreTest, NewerSchemaIsRefusedWithFailedPrecondition) {
  { RawDb(path_).Exec("PRAGMA user_version = 7"); }
  auto store = SqliteMapStore::Open(path_, {});
  ASSERT_EQ(store.status().code(), absl::StatusCode::kFailedPrecondition) << store.status();
  EXPECT_THAT(
      store.status().message(),
      HasSubstr(absl::StrCat("database schema version 7 is newer than this loopmapd "
                             "(knows ",
                             sqlite_internal::EmbeddedMigrations().size(), "); upgrade loopmapd")));
  EXPECT_EQ(RawDb(path_).Text("PRAGMA user_version"), "7");  // Untouched.
}

TEST_F(SqliteMapStoreTest, ReopenedFileKeepsCommittedData) {
  MapId map;
  {
    auto store = OpenOrDie();
    auto created = store->CreateMap("lab", "{}");
    ASSERT_TRUE(created.ok());
    map = created->id;
    std::vector<JournaledEdit> batch = {Keyframe(0), Keyframe(1), Keyframe(2)};
    ASSERT_TRUE(store->Commit(map, batch).ok());
  }
  auto store = OpenOrDie();
  auto found = store->GetMap("lab");
  ASSERT_TRUE(found.ok()) << found.status();
  EXPECT_EQ(found->id, map);
  auto loaded = store->LoadMap(map);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_EQ(loaded->head, VersionId(2));
  EXPECT_THAT(loaded->nodes, SizeIs(3));
  EXPECT_THAT(loaded->edges, SizeIs(2));
  // Edge ids continue after reopen.
  std::vector<JournaledEdit> next = {Keyframe(3)};
  ASSERT_TRUE(store->Commit(map, next).ok());
  auto page = store->ReadGraph(map, Page(VersionId(), 1));
  ASSERT_TRUE(page.ok());
  ASSERT_THAT(page->edges, SizeIs(1));
  EXPECT_EQ(page->edges[0].edge_id, 2);
}

// Fails at one fault point, once.
class FailOnceAt final : public FaultInjector {
 public:
  explicit FailOnceAt(FaultPoint point) : point_(point) {}
  absl::Status At(FaultPoint point) override {
    if (point != point_ || fired_) return absl::OkStatus();
    fired_ = true;
    return absl::UnavailableError(absl::StrCat("injected at ", std::string(FaultPointName(point))));
  }

 private:
  const FaultPoint point_;
  bool fired_ = false;
};

TEST_F(SqliteMapStoreTest, FaultBeforeCommitFailsTheCommitAndWritesNothing) {
  FailOnceAt faults(FaultPoint::kBeforeCommit);
  SqliteOptions options;
  options.faults = &faults;
  auto store = OpenOrDie(options);
  auto map = store->CreateMap("lab", "{}");
  ASSERT_TRUE(map.ok());
  std::vector<JournaledEdit> batch = {Keyframe(0), Keyframe(1)};
  const absl::Status failed = store->Commit(map->id, batch);
  EXPECT_EQ(failed.code(), absl::StatusCode::kUnavailable) << failed;
  EXPECT_THAT(failed.message(), HasSubstr("injected at before_commit"));
  auto loaded = store->LoadMap(map->id);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_THAT(loaded->nodes, SizeIs(0));
  // The same batch commits once the fault is gone: nothing half-written.
  ASSERT_TRUE(store->Commit(map->id, batch).ok());
  EXPECT_THAT(store->LoadMap(map->id)->nodes, SizeIs(2));
}

TEST_F(SqliteMapStoreTest, FaultAfterCommitFailsTheCallButTheBatchIsDurable) {
  FailOnceAt faults(FaultPoint::kAfterCommit);
  SqliteOptions options;
  options.faults = &faults;
  MapId map;
  {
    auto store = OpenOrDie(options);
    auto created = store->CreateMap("lab", "{}");
    ASSERT_TRUE(created.ok());
    map = created->id;
    std::vector<JournaledEdit> batch = {Keyframe(0), Keyframe(1)};
    EXPECT_THAT(store->Commit(map, batch).message(), HasSubstr("injected at after_commit"));
  }
  auto store = OpenOrDie();
  auto loaded = store->LoadMap(map);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_THAT(loaded->nodes, SizeIs(2));
  auto journal = store->FindJournal(map, "r1", 1);
  ASSERT_TRUE(journal.ok()) << journal.status();
  EXPECT_TRUE(journal->has_value());
}

TEST_F(SqliteMapStoreTest, FileUsesWalAndPassesIntegrityCheck) {
  auto store = OpenOrDie();
  auto map = store->CreateMap("lab", "");
  ASSERT_TRUE(map.ok());
  std::vector<JournaledEdit> batch = {Keyframe(0), Keyframe(1)};
  batch[1].edit.closure = Closure(0, 1, ClosureState::kAccepted);
  ASSERT_TRUE(store->Commit(map->id, batch).ok());
  EXPECT_TRUE(store->CheckIntegrity().ok()) << store->CheckIntegrity();
  RawDb raw(path_);
  EXPECT_EQ(raw.Text("PRAGMA journal_mode"), "wal");
  EXPECT_EQ(raw.Text("PRAGMA integrity_check"), "ok");
  EXPECT_EQ(raw.Text("SELECT COUNT(*) FROM pragma_foreign_key_check"), "0");
}

TEST_F(SqliteMapStoreTest, ClosureTransitionsAreRecordedAtCreationAndOnChange) {
  auto store = OpenOrDie();
  auto map = store->CreateMap("lab", "");
  ASSERT_TRUE(map.ok());
  std::vector<JournaledEdit> first = {Keyframe(0), Keyframe(1)};
  first[1].edit.closure = Closure(5, 1, ClosureState::kPending);
  ASSERT_TRUE(store->Commit(map->id, first).ok());
  std::vector<JournaledEdit> second = {Keyframe(2)};
  second[0].edit.closure = Closure(5, 1, ClosureState::kAccepted);
  ASSERT_TRUE(store->Commit(map->id, second).ok());

  RawDb raw(path_);
  EXPECT_EQ(raw.Text("SELECT COUNT(*) FROM closure_transitions WHERE closure_id = 5"), "2");
  EXPECT_EQ(raw.Text("SELECT IFNULL(from_state, 'NULL') || '>' || to_state || '@' || version || "
                     "'/' || actor || '/' || at_micros FROM closure_transitions "
                     "ORDER BY transition_id LIMIT 1"),
            "NULL>pending@1/rank_based/haar+orb/1");
  EXPECT_EQ(raw.Text("SELECT from_state || '>' || to_state || '@' || version FROM "
                     "closure_transitions ORDER BY transition_id DESC LIMIT 1"),
            "pending>accepted@2");
}

TEST_F(SqliteMapStoreTest, CorruptClosureRowIsDataLoss) {
  MapId map;
  {
    auto store = OpenOrDie();
    auto created = store->CreateMap("lab", "");
    ASSERT_TRUE(created.ok());
    map = created->id;
    std::vector<JournaledEdit> batch = {Keyframe(0), Keyframe(1)};
    batch[1].edit.closure = Closure(3, 1, ClosureState::kAccepted);
    ASSERT_TRUE(store->Commit(map, batch).ok());
  }
  {
    RawDb raw(path_);
    raw.Exec("PRAGMA ignore_check_constraints = ON");
    raw.Exec("UPDATE closures SET state = 'maybe'");
  }
  auto store = OpenOrDie();
  auto closures = store->ListClosures(map);
  ASSERT_EQ(closures.status().code(), absl::StatusCode::kDataLoss) << closures.status();
  EXPECT_THAT(closures.status().message(), HasSubstr("closure 3"));
  EXPECT_THAT(closures.status().message(), HasSubstr("maybe"));
  EXPECT_EQ(store->LoadMap(map).status().code(), absl::StatusCode::kDataLoss);
}

// The names the code decides on (descriptor kinds, detectors, audit stages,
// outcomes and thresholds) are refused when no version wrote them, with the
// row and the bad text named.
TEST_F(SqliteMapStoreTest, UnknownNamesAreDataLossNamingTheRow) {
  struct Case {
    const char* update;
    const char* row;
    const char* text;
  };
  const Case cases[] = {
      {"UPDATE descriptors SET kind = 'sift'", "descriptor of node 1", "sift"},
      {"UPDATE closures SET detector = 'haar_only'", "closure 3", "haar_only"},
      {"UPDATE candidate_audit SET stage = 'final'", "audit of node 1", "final"},
      {"UPDATE candidate_audit SET outcome = 'maybe'", "audit of node 1", "maybe"},
      {"UPDATE candidate_audit SET thresholds = '[20]'", "audit of node 1", "[20]"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.update);
    std::filesystem::remove(path_);
    MapId map;
    {
      auto store = OpenOrDie();
      auto created = store->CreateMap("lab", "");
      ASSERT_TRUE(created.ok());
      map = created->id;
      std::vector<JournaledEdit> batch = {Keyframe(0), Keyframe(1)};
      batch[1].edit.descriptors = {{NodeId(1), DescriptorRecordKind::kHaar, "sig"}};
      batch[1].edit.closure = Closure(3, 1, ClosureState::kAccepted);
      CandidateAudit audit;
      audit.query = NodeId(1);
      audit.stage = AuditStage::kSelection;
      audit.outcome = AuditOutcome::kAccepted;
      audit.thresholds = {{"min_inliers", int64_t{20}}};
      audit.closure = ClosureId(3);
      batch[1].edit.audit = {audit};
      ASSERT_TRUE(store->Commit(map, batch).ok());
      ASSERT_TRUE(store->LoadMap(map).ok());
      ASSERT_TRUE(store->GetClosure(map, ClosureId(3)).ok());
    }
    RawDb(path_).Exec(c.update);
    auto store = OpenOrDie();
    absl::Status status = store->LoadMap(map).status();
    if (status.ok()) status = store->GetClosure(map, ClosureId(3)).status();
    ASSERT_EQ(status.code(), absl::StatusCode::kDataLoss) << status;
    EXPECT_THAT(status.message(), HasSubstr(c.row));
    EXPECT_THAT(status.message(), HasSubstr(c.text));
  }
}

TEST_F(SqliteMapStoreTest, WrongColumnTypeIsDataLoss) {
  MapId map;
  {
    auto store = OpenOrDie();
    auto created = store->CreateMap("lab", "");
    ASSERT_TRUE(created.ok());
    map = created->id;
    std::vector<JournaledEdit> batch = {Keyframe(0)};
    ASSERT_TRUE(store->Commit(map, batch).ok());
  }
  { RawDb(path_).Exec("UPDATE nodes SET odom_x = 'garbage'"); }
  auto store = OpenOrDie();
  auto loaded = store->LoadMap(map);
  ASSERT_EQ(loaded.status().code(), absl::StatusCode::kDataLoss) << loaded.status();
  EXPECT_THAT(loaded.status().message(), HasSubstr("node 0"));
  EXPECT_THAT(loaded.status().message(), HasSubstr("odom_x"));
}

TEST_F(SqliteMapStoreTest, HeadSkipsAbandonedVersions) {
  MapId map;
  {
    auto store = OpenOrDie();
    auto created = store->CreateMap("lab", "");
    ASSERT_TRUE(created.ok());
    map = created->id;
    std::vector<JournaledEdit> batch = {Keyframe(0), Keyframe(1), Keyframe(2)};
    ASSERT_TRUE(store->Commit(map, batch).ok());
  }
  {
    RawDb(path_).Exec(
        "UPDATE map_versions SET state = 'abandoned', abandoned_reason = 'false closure' "
        "WHERE version = 2");
  }
  auto store = OpenOrDie();
  // A replay re-creates node 2 on a new branch, at version 3.
  JournaledEdit replayed = Keyframe(2);
  replayed.journal.seq = 3;
  replayed.edit.version = {VersionId(3), VersionId(1), "replay", 3, false, ""};
  replayed.edit.node.created_version = VersionId(3);
  replayed.edit.node.T_world_node = {2.5, 0.0, 0.0};
  ASSERT_TRUE(store->Commit(map, {&replayed, 1}).ok());

  auto loaded = store->LoadMap(map);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_EQ(loaded->head, VersionId(3));
  ASSERT_THAT(loaded->nodes, SizeIs(3));
  EXPECT_EQ(loaded->nodes[2].created_version, VersionId(3));
  EXPECT_EQ(loaded->nodes[2].T_world_node, (Pose2{2.5, 0.0, 0.0}));
  EXPECT_THAT(loaded->edges, SizeIs(2));  // Edge 0 (v1) and the replayed edge 2 (v3).

  // The abandoned version still reads back as it was.
  auto old = store->ReadGraph(map, Page(VersionId(2)));
  ASSERT_TRUE(old.ok()) << old.status();
  ASSERT_THAT(old->nodes, SizeIs(3));
  EXPECT_EQ(old->nodes[2].T_world_node, (Pose2{2.0, 0.0, 0.0}));
}

TEST_F(SqliteMapStoreTest, LockedDatabaseIsUnavailableAndCommitsNothing) {
  SqliteOptions options;
  options.busy_timeout_ms = 50;
  auto store = OpenOrDie(options);
  auto map = store->CreateMap("lab", "");
  ASSERT_TRUE(map.ok());
  RawDb other(path_);
  other.Exec("BEGIN IMMEDIATE");
  std::vector<JournaledEdit> batch = {Keyframe(0)};
  absl::Status status = store->Commit(map->id, batch);
  EXPECT_EQ(status.code(), absl::StatusCode::kUnavailable) << status;
  EXPECT_THAT(status.message(), HasSubstr("map 1"));
  other.Exec("ROLLBACK");
  auto versions = store->ListVersions(map->id);
  ASSERT_TRUE(versions.ok());
  EXPECT_TRUE(versions->empty());
  EXPECT_TRUE(store->Commit(map->id, batch).ok());
}

TEST_F(SqliteMapStoreTest, ReadsSeeCommitsImmediately) {
  auto store = OpenOrDie();
  auto map = store->CreateMap("lab", "");
  ASSERT_TRUE(map.ok());
  for (int n = 0; n < 5; ++n) {
    std::vector<JournaledEdit> batch = {Keyframe(n)};
    ASSERT_TRUE(store->Commit(map->id, batch).ok());
    auto page = store->ReadGraph(map->id, {});
    ASSERT_TRUE(page.ok());
    EXPECT_EQ(page->version, VersionId(n));
    EXPECT_THAT(page->nodes, SizeIs(n + 1));
  }
}

// A v2 database's edges (before GraphEdge::information) read back with no
// stated information: their sigmas are it, as before.
TEST_F(SqliteMapStoreTest, VersionTwoEdgesKeepTheirSigmasAfterTheMigration) {
  ASSERT_NO_FATAL_FAILURE(CreateOldDatabase(
      2,
      "INSERT INTO maps (map_id, name, created_micros) VALUES (1, 'lab', 10);"
      "INSERT INTO map_versions (map_id, version, cause, created_micros) "
      "VALUES (1, 0, 'keyframe', 11);"
      "INSERT INTO map_versions (map_id, version, parent, cause, created_micros) "
      "VALUES (1, 1, 0, 'keyframe', 12);"
      "INSERT INTO nodes VALUES (1, 0, 0, 'r1', 0, 0.0, 0, 0, 0);"
      "INSERT INTO nodes VALUES (1, 1, 1, 'r1', 1, 0.5, 1, 0, 0);"
      "INSERT INTO node_poses VALUES (1, 0, 0, 0, 0, 0, 0);"
      "INSERT INTO node_poses VALUES (1, 1, 1, 1, 0, 0, 0.1);"
      "INSERT INTO edges VALUES (1, 0, 0, 1, 'odometry', 1, 0, 0, 0.1, 0.02, 1);"));
  auto store = OpenOrDie();
  ASSERT_NE(store, nullptr);
  EXPECT_EQ(RawDb(path_).Text("PRAGMA user_version"), LatestSchemaVersion());
  auto loaded = store->LoadMap(MapId(1));
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  ASSERT_THAT(loaded->edges, SizeIs(1));
  EXPECT_FALSE(loaded->edges[0].edge.information.has_value());
  EXPECT_DOUBLE_EQ(loaded->edges[0].edge.variance, 0.1);
}

TEST_F(SqliteMapStoreTest, VersionOneDatabaseMigratesInPlace) {
  // A database as a v1 loopmapd left it: the 0001 schema and some rows.
  ASSERT_NO_FATAL_FAILURE(CreateOldDatabase(
      1,
      "INSERT INTO maps (map_id, name, created_micros) VALUES (1, 'lab', 10);"
      "INSERT INTO map_versions (map_id, version, cause, created_micros) "
      "VALUES (1, 0, 'keyframe', 11);"
      "INSERT INTO map_versions (map_id, version, parent, cause, created_micros, "
      "state, abandoned_reason) VALUES (1, 1, 0, 'keyframe', 12, 'abandoned', 'old');"
      "INSERT INTO closures VALUES (1, 3, 1, 0, 'accepted', 1, 1, 1, 1, 0, 0, 0, "
      "zeroblob(72), 'm', 0, 'rank_based/haar', 'ok');"
      "INSERT INTO closure_transitions (map_id, closure_id, from_state, to_state, "
      "version, actor, reason, at_micros) "
      "VALUES (1, 3, NULL, 'accepted', 0, 'rank_based/haar', 'ok', 11);"));
  EXPECT_EQ(RawDb(path_).Text("SELECT COUNT(*) FROM sqlite_schema WHERE name = 'restorations'"),
            "0");
  auto store = OpenOrDie();
  ASSERT_NE(store, nullptr);
  RawDb raw(path_);
  EXPECT_EQ(raw.Text("PRAGMA user_version"), LatestSchemaVersion());
  EXPECT_EQ(raw.Text("SELECT COUNT(*) FROM sqlite_schema WHERE name = 'restorations'"), "1");
  EXPECT_EQ(raw.Text("SELECT IFNULL(restoration_id, 'NULL') FROM closure_transitions"), "NULL");

  const MapId map(1);
  auto versions = store->ListVersions(map);
  ASSERT_TRUE(versions.ok()) << versions.status();
  ASSERT_THAT(*versions, SizeIs(2));
  EXPECT_FALSE((*versions)[0].abandoned);
  EXPECT_TRUE((*versions)[1].abandoned);
  EXPECT_EQ((*versions)[1].abandoned_reason, "old");
  auto loaded = store->LoadMap(map);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_EQ(loaded->head, VersionId(0));
  EXPECT_EQ(loaded->last_version, VersionId(1));
  // The detector's old name reads as the rank-based detector; a method no
  // version names is kept as it was stored.
  ASSERT_THAT(loaded->closures, SizeIs(1));
  EXPECT_EQ(loaded->closures[0].detector, ClosureDetector::kRankBased);
  EXPECT_EQ(loaded->closures[0].evidence.method, PoseMethod::kUnknown);
  EXPECT_EQ(PoseMethodText(loaded->closures[0].evidence), "m");

  // The migrated file takes restorations.
  JournaledEdit pure;
  pure.restoration.emplace();
  pure.restoration->closure = ClosureId(3);
  pure.restoration->restored_version = VersionId(0);
  pure.restoration->revocations = {{ClosureId(3), ClosureState::kRevoked, "operator:x", "no"}};
  pure.restoration->at_micros = 99;
  ASSERT_TRUE(store->Commit(map, {&pure, 1}).ok());
  auto restorations = store->ListRestorations(map);
  ASSERT_TRUE(restorations.ok()) << restorations.status();
  ASSERT_THAT(*restorations, SizeIs(1));
  ASSERT_THAT((*restorations)[0].revocations, SizeIs(1));
  EXPECT_EQ((*restorations)[0].revocations[0].closure, ClosureId(3));
  EXPECT_EQ((*restorations)[0].revocations[0].reason, "no");
  EXPECT_TRUE(store->CheckIntegrity().ok()) << store->CheckIntegrity();
}

TEST_F(SqliteMapStoreTest, RestorationRowsAndTransitionsAreLinked) {
  auto store = OpenOrDie();
  auto created = store->CreateMap("lab", "");
  ASSERT_TRUE(created.ok());
  const MapId map = created->id;
  std::vector<JournaledEdit> batch = {Keyframe(0), Keyframe(1), Keyframe(2), Keyframe(3)};
  batch[2].edit.closure = Closure(4, 2, ClosureState::kAccepted);
  batch[3].edit.closure = Closure(5, 3, ClosureState::kPending);
  ASSERT_TRUE(store->Commit(map, batch).ok());

  JournaledEdit replay = Keyframe(2);
  replay.replay = true;
  replay.journal.response = "new ack";
  replay.edit.version = {VersionId(4), VersionId(1), "replay", 444, false, ""};
  replay.edit.node.created_version = VersionId(4);
  replay.restoration.emplace();
  RestorationRecord& restoration = *replay.restoration;
  restoration.closure = ClosureId(4);
  restoration.restored_version = VersionId(1);
  restoration.forced_robot_id = "r1";
  restoration.forced_seq = 2;
  restoration.revocations = {{ClosureId(4), ClosureState::kRevoked, "operator:a", "false"},
                             {ClosureId(5), ClosureState::kRevoked, "restoration", "after"}};
  restoration.actor = "operator:a";
  restoration.reason = "bad closure";
  restoration.replayed_inputs = 1;
  restoration.new_head = VersionId(4);
  restoration.at_micros = 777;
  JournaledEdit validate = Keyframe(5);
  validate.edit.version.created_micros = 555;
  validate.edit.node.created_version = VersionId(5);
  validate.edit.version.parent = VersionId(4);
  validate.edit.odometry_edge = OdometryEdge(2, 5);
  validate.edit.closure_changes = {{ClosureId(5), ClosureState::kAccepted, "validator", "ok"}};
  std::vector<JournaledEdit> restore = {replay, validate};
  ASSERT_TRUE(store->Commit(map, restore).ok());

  RawDb raw(path_);
  EXPECT_EQ(raw.Text("SELECT group_concat(version || ':' || state || ':' || "
                     "IFNULL(abandoned_reason, '-'), ' ') FROM map_versions"),
            "0:active:- 1:active:- 2:abandoned:bad closure 3:abandoned:bad closure "
            "4:active:- 5:active:-");
  EXPECT_EQ(raw.Text("SELECT restoration_id || '/' || closure_id || '/' || restored_version || "
                     "'/' || forced_robot_id || '/' || forced_seq || '/' || actor || '/' || "
                     "reason || '/' || replayed_inputs || '/' || new_head || '/' || at_micros "
                     "FROM restorations"),
            "1/4/1/r1/2/operator:a/bad closure/1/4/777");
  // Revocations: at the restoration's new head and time, linked to it; the
  // validation: at its edit's version and time, unlinked.
  EXPECT_EQ(raw.Text("SELECT group_concat(closure_id || ':' || from_state || '>' || to_state || "
                     "'@' || version || '/' || actor || '/' || reason || '/' || at_micros || "
                     "'/' || IFNULL(restoration_id, 'NULL'), ' ') FROM (SELECT * FROM "
                     "closure_transitions WHERE from_state IS NOT NULL ORDER BY transition_id)"),
            "4:accepted>revoked@4/operator:a/false/777/1 "
            "5:pending>revoked@4/restoration/after/777/1 "
            "5:revoked>accepted@5/validator/ok/555/NULL");
  EXPECT_EQ(raw.Text("SELECT state || '/' || reason FROM closures WHERE closure_id = 5"),
            "accepted/ok");
  EXPECT_EQ(raw.Text("SELECT response FROM journal WHERE seq = 2"), "new ack");
  EXPECT_EQ(raw.Text("SELECT COUNT(*) FROM journal"), "5");
  EXPECT_TRUE(store->CheckIntegrity().ok()) << store->CheckIntegrity();

  // A restoration without a new head records its revocations at the
  // restoration point.
  JournaledEdit pure;
  pure.restoration = restoration;
  pure.restoration->restored_version = VersionId(0);
  pure.restoration->new_head = VersionId();
  pure.restoration->revocations = {{ClosureId(5), ClosureState::kRevoked, "operator:b", "no"}};
  ASSERT_TRUE(store->Commit(map, {&pure, 1}).ok());
  EXPECT_EQ(raw.Text("SELECT version || '/' || restoration_id FROM closure_transitions "
                     "ORDER BY transition_id DESC LIMIT 1"),
            "0/2");
  EXPECT_EQ(raw.Text("SELECT IFNULL(new_head, 'NULL') FROM restorations WHERE restoration_id = 2"),
            "NULL");
  EXPECT_EQ(raw.Text("SELECT COUNT(*) FROM journal"), "5");  // No journal row for it.
}

TEST_F(SqliteMapStoreTest, DeleteMapLeavesNoRowOfItInAnyTable) {
  auto store = OpenOrDie();
  ASSERT_NE(store, nullptr);
  auto doomed = store->CreateMap("doomed", "");
  auto kept = store->CreateMap("kept", "");
  ASSERT_TRUE(doomed.ok() && kept.ok());
  for (MapId map : {doomed->id, kept->id}) {
    std::vector<JournaledEdit> batch(2);
    for (int n = 0; n < 2; ++n) {
      JournaledEdit& item = batch[n];
      item.journal = {"r1", n, 0.5 * n, "input", "ack", std::nullopt};
      item.edit.version = {
          VersionId(n + 1), n > 0 ? VersionId(n) : VersionId(), "kf", 1, false, ""};
      item.edit.node.id = NodeId(n);
      item.edit.node.robot_id = "r1";
      item.edit.node.seq = n;
      item.edit.node.created_version = VersionId(n + 1);
      item.edit.descriptors.push_back({NodeId(n), DescriptorRecordKind::kRaw, "d"});
      if (n == 1) {
        item.edit.odometry_edge = OdometryEdge(0, 1);
        ClosureRecord closure;
        closure.id = ClosureId(1);
        closure.query = NodeId(1);
        closure.matched = NodeId(0);
        closure.state = ClosureState::kPending;
        closure.created_version = VersionId(2);
        item.edit.closure = closure;
        CandidateAudit audit;
        audit.query = NodeId(1);
        audit.candidate = NodeId(0);
        item.edit.audit.push_back(audit);
      }
    }
    ASSERT_TRUE(store->Commit(map, batch).ok());
  }
  ASSERT_TRUE(store->DeleteMap(doomed->id).ok());
  RawDb raw(path_);
  const std::string tables_with_map_id =
      "SELECT m.name FROM sqlite_schema AS m WHERE m.type = 'table' AND EXISTS (SELECT 1 FROM "
      "pragma_table_info(m.name) WHERE name = 'map_id')";
  // Every table that names maps (whichever migration added it): no row of
  // the deleted map, and the kept map's nodes all there.
  const std::vector<std::string> tables =
      absl::StrSplit(raw.Text("SELECT group_concat(name) FROM (" + tables_with_map_id + ")"), ',');
  EXPECT_GE(tables.size(), 13u);
  for (const std::string& table : tables) {
    EXPECT_EQ(raw.Text(absl::StrCat("SELECT COUNT(*) FROM ", table,
                                    " WHERE map_id = ", doomed->id.value())),
              "0")
        << table;
  }
  EXPECT_EQ(raw.Text(absl::StrCat("SELECT COUNT(*) FROM nodes WHERE map_id = ", kept->id.value())),
            "2");
  EXPECT_TRUE(store->CheckIntegrity().ok()) << store->CheckIntegrity();
}

}  // namespace
}  // namespace loopmap
