#include "bench/ingest_baseline.h"

#include <sqlite3.h>

#include <chrono>
#include <memory>
#include <random>

#include "absl/strings/str_format.h"

namespace loopmap::bench {
namespace {

struct CloseDb {
  void operator()(sqlite3* db) const { sqlite3_close(db); }
};
struct Finalize {
  void operator()(sqlite3_stmt* statement) const { sqlite3_finalize(statement); }
};

absl::Status Exec(sqlite3* db, const char* sql) {
  if (sqlite3_exec(db, sql, nullptr, nullptr, nullptr) == SQLITE_OK) return absl::OkStatus();
  return absl::UnavailableError(absl::StrFormat("%s: %s", sql, sqlite3_errmsg(db)));
}

}  // namespace

absl::StatusOr<BaselineResult> RawSqliteInsert(const std::string& path, bool full_sync,
                                               int rows_per_txn, int rows) {
  sqlite3* raw_db = nullptr;
  const int opened = sqlite3_open(path.c_str(), &raw_db);
  std::unique_ptr<sqlite3, CloseDb> db(raw_db);
  if (opened != SQLITE_OK) return absl::UnavailableError("cannot open " + path);
  for (const char* sql : {"PRAGMA journal_mode = WAL",
                          full_sync ? "PRAGMA synchronous = FULL" : "PRAGMA synchronous = NORMAL",
                          "CREATE TABLE rows (id INTEGER PRIMARY KEY, data BLOB NOT NULL)"}) {
    if (absl::Status status = Exec(db.get(), sql); !status.ok()) return status;
  }
  sqlite3_stmt* raw_insert = nullptr;
  if (sqlite3_prepare_v2(db.get(), "INSERT INTO rows (id, data) VALUES (?1, ?2)", -1, &raw_insert,
                         nullptr) != SQLITE_OK) {
    return absl::InternalError(sqlite3_errmsg(db.get()));
  }
  std::unique_ptr<sqlite3_stmt, Finalize> insert(raw_insert);
  std::string blob(1024, '\0');
  std::mt19937_64 rng(7);
  for (char& c : blob) c = static_cast<char>(rng());

  const auto start = std::chrono::steady_clock::now();
  for (int done = 0; done < rows;) {
    if (absl::Status status = Exec(db.get(), "BEGIN IMMEDIATE"); !status.ok()) return status;
    for (int i = 0; i < rows_per_txn && done < rows; ++i, ++done) {
      sqlite3_bind_int64(insert.get(), 1, done);
      sqlite3_bind_blob(insert.get(), 2, blob.data(), static_cast<int>(blob.size()), SQLITE_STATIC);
      if (sqlite3_step(insert.get()) != SQLITE_DONE) {
        return absl::UnavailableError(sqlite3_errmsg(db.get()));
      }
      sqlite3_reset(insert.get());
    }
    if (absl::Status status = Exec(db.get(), "COMMIT"); !status.ok()) return status;
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return BaselineResult{rows_per_txn, rows, seconds};
}

}  // namespace loopmap::bench
