// sqlite_insert_bench: how close SqliteMapStore::Commit gets to raw SQLite.
//
// Baselines (raw SQLite, WAL, synchronous=FULL, 1 KiB blob rows):
//   - 100 rows per transaction (what group commit can reach),
//   - 1 row per fsync-ed transaction (what a commit per keyframe costs).
// Then SqliteMapStore::Commit of KeyframeEdits (journal entry, version, node,
// odometry edge, one 1 KiB descriptor each) at batch sizes 1, 10 and 100 on
// the same kind of file, and LoadMap of the 100-batch map (restart cost).
// Prints one JSON object to stdout.
//
// Usage: sqlite_insert_bench [--scale=F] [--synchronous=full|normal]
//   --scale multiplies the row counts (default 1; 0.1 for a smoke run).
#include <sqlite3.h>
#include <stdlib.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "base/json_number.h"
#include "storage/sqlite/sqlite_map_store.h"
#include "tools/flags.h"

namespace loopmap {
namespace {

constexpr size_t kBlobBytes = 1024;

struct Result {
  std::string name;
  int rows_per_txn = 0;
  int rows = 0;
  double seconds = 0.0;
};

// A run too fast for the clock makes its rates null (JsonNumber).
nlohmann::ordered_json ToJson(const Result& r) {
  return {{"name", r.name},
          {"rows_per_txn", r.rows_per_txn},
          {"rows", r.rows},
          {"seconds", JsonNumber(r.seconds)},
          {"rows_per_s", JsonNumber(r.rows / r.seconds)},
          {"txn_per_s", JsonNumber(r.rows / r.seconds / r.rows_per_txn)}};
}

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void Check(bool ok, const std::string& what) {
  if (!ok) {
    std::fprintf(stderr, "sqlite_insert_bench: %s\n", what.c_str());
    std::exit(1);
  }
}

void Exec(sqlite3* db, const char* sql) {
  Check(sqlite3_exec(db, sql, nullptr, nullptr, nullptr) == SQLITE_OK,
        absl::StrCat(sql, ": ", sqlite3_errmsg(db)));
}

Result RawInsert(const std::string& path, bool full_sync, int rows_per_txn, int rows) {
  sqlite3* db = nullptr;
  Check(sqlite3_open(path.c_str(), &db) == SQLITE_OK, "open " + path);
  Exec(db, "PRAGMA journal_mode = WAL");
  Exec(db, full_sync ? "PRAGMA synchronous = FULL" : "PRAGMA synchronous = NORMAL");
  Exec(db, "CREATE TABLE IF NOT EXISTS rows (id INTEGER PRIMARY KEY, data BLOB NOT NULL)");
  sqlite3_stmt* insert = nullptr;
  Check(sqlite3_prepare_v2(db, "INSERT INTO rows (data) VALUES (?1)", -1, &insert, nullptr) ==
            SQLITE_OK,
        "prepare");
  const std::string blob(kBlobBytes, 'x');
  const auto start = std::chrono::steady_clock::now();
  for (int done = 0; done < rows;) {
    Exec(db, "BEGIN IMMEDIATE");
    for (int i = 0; i < rows_per_txn && done < rows; ++i, ++done) {
      sqlite3_bind_blob(insert, 1, blob.data(), static_cast<int>(blob.size()), SQLITE_STATIC);
      Check(sqlite3_step(insert) == SQLITE_DONE, sqlite3_errmsg(db));
      sqlite3_reset(insert);
    }
    Exec(db, "COMMIT");
  }
  Result result{"raw_sqlite_1KiB_blob", rows_per_txn, rows, SecondsSince(start)};
  sqlite3_finalize(insert);
  sqlite3_close(db);
  return result;
}

JournaledEdit Keyframe(int64_t n, const std::string& descriptor) {
  JournaledEdit item;
  item.journal = {"r1", n, 0.1 * n, std::string(64, 'i'), std::string(32, 'a'), std::nullopt};
  KeyframeEdit& edit = item.edit;
  edit.version = {VersionId(n), n > 0 ? VersionId(n - 1) : VersionId(), "keyframe", n, false, ""};
  edit.node.id = NodeId(n);
  edit.node.robot_id = "r1";
  edit.node.seq = n;
  edit.node.stamp = 0.1 * n;
  edit.node.T_odom_robot = {0.5 * n, 0.0, 0.0};
  edit.node.T_world_node = {0.5 * n, 0.0, 0.0};
  edit.node.variance = 0.01 * n;
  edit.node.created_version = VersionId(n);
  if (n > 0) {
    GraphEdge edge;
    edge.from = NodeId(n - 1);
    edge.to = NodeId(n);
    edge.T_from_to = {0.5, 0.0, 0.0};
    edge.variance = 0.01;
    edit.odometry_edge = edge;
  }
  edit.descriptors.push_back({NodeId(n), DescriptorRecordKind::kHaar, descriptor});
  return item;
}

// Commits `rows` keyframes in batches of `batch_size`; with `load`, also times
// LoadMap of the result (what a server restart costs).
std::vector<Result> StoreCommit(const std::string& path, bool full_sync, int batch_size, int rows,
                                bool load = false) {
  SqliteOptions options;
  options.synchronous =
      full_sync ? SqliteOptions::Synchronous::kFull : SqliteOptions::Synchronous::kNormal;
  auto store = SqliteMapStore::Open(path, options);
  Check(store.ok(), std::string(store.status().message()));
  auto map = (*store)->CreateMap("bench", "");
  Check(map.ok(), std::string(map.status().message()));
  const std::string descriptor(kBlobBytes, 'd');
  // Build every edit first: the timing covers Commit only.
  std::vector<JournaledEdit> edits;
  edits.reserve(rows);
  for (int n = 0; n < rows; ++n) edits.push_back(Keyframe(n, descriptor));
  const auto start = std::chrono::steady_clock::now();
  for (int done = 0; done < rows; done += batch_size) {
    const size_t count = static_cast<size_t>(std::min(batch_size, rows - done));
    absl::Status status = (*store)->Commit(map->id, std::span(edits).subspan(done, count));
    Check(status.ok(), std::string(status.message()));
  }
  std::vector<Result> results = {{"SqliteMapStore_Commit_KeyframeEdit_1KiB_descriptor", batch_size,
                                  rows, SecondsSince(start)}};
  if (load) {
    const auto load_start = std::chrono::steady_clock::now();
    auto loaded = (*store)->LoadMap(map->id);
    Check(loaded.ok() && loaded->nodes.size() == static_cast<size_t>(rows), "LoadMap");
    results.push_back({"SqliteMapStore_LoadMap_nodes", rows, rows, SecondsSince(load_start)});
  }
  return results;
}

int Main(int argc, char** argv) {
  double scale = 1.0;
  bool full_sync = true;
  CLI::App app("Raw SQLite inserts beside SqliteMapStore commits of the same rows",
               "sqlite_insert_bench");
  app.add_option("--scale", scale, "rows of every run times this")
      ->check(AtLeast(0))
      ->capture_default_str();
  AddChoice(app, "--synchronous", full_sync, {{"full", true}, {"normal", false}},
            "SQLite synchronous mode");
  if (std::optional<int> exit_code = ParseBenchFlags(app, argc, argv)) return *exit_code;
  auto rows = [&](int n) { return std::max(1, static_cast<int>(n * scale)); };

  char dir_template[] = "/tmp/sqlite_insert_bench.XXXXXX";
  Check(mkdtemp(dir_template) != nullptr, "mkdtemp");
  const std::filesystem::path dir(dir_template);
  int file_number = 0;
  auto fresh_file = [&] { return (dir / absl::StrCat("db", file_number++, ".sqlite")).string(); };

  std::vector<Result> results;
  results.push_back(RawInsert(fresh_file(), full_sync, 100, rows(20000)));
  results.push_back(RawInsert(fresh_file(), full_sync, 1, rows(1000)));
  for (const auto& [batch, count] :
       {std::pair(1, 1000), std::pair(10, 5000), std::pair(100, 20000)}) {
    for (Result& r : StoreCommit(fresh_file(), full_sync, batch, rows(count), batch == 100)) {
      results.push_back(std::move(r));
    }
  }
  std::filesystem::remove_all(dir);

  nlohmann::ordered_json json = nlohmann::ordered_json::array();
  for (const Result& r : results) json.push_back(ToJson(r));
  const nlohmann::ordered_json out = {
      {"benchmark", "sqlite_insert"},
      {"synchronous", full_sync ? "FULL" : "NORMAL"},
      {"blob_bytes", kBlobBytes},
      {"reference_rows_per_s", {{"raw_100_per_txn", 110000}, {"raw_1_per_txn", 5700}}},
      {"results", json}};
  std::printf("%s\n", DumpJson(out, 2).c_str());
  return 0;
}

}  // namespace
}  // namespace loopmap

int main(int argc, char** argv) { return loopmap::Main(argc, argv); }
