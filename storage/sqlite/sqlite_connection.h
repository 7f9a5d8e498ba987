// Connection: one SQLite connection with its cache of prepared statements.
//
// Prepare() returns a handle to a cached statement that resets itself when the
// handle goes out of scope, so hot paths (Commit) prepare each SQL text once per
// connection. Transaction() runs a function between BEGIN and COMMIT and rolls
// back on any error.
//
// Thread-safety: none. The owner (SqliteMapStore) guards each Connection with
// its own mutex; SQLite is opened with SQLITE_OPEN_NOMUTEX accordingly.
#ifndef LOOPMAP_STORAGE_SQLITE_SQLITE_CONNECTION_H_
#define LOOPMAP_STORAGE_SQLITE_SQLITE_CONNECTION_H_

#include <sqlite3.h>

#include <cstdint>
#include <memory>
#include <string>
#include <utility>

#include "absl/container/flat_hash_map.h"
#include "absl/functional/function_ref.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "storage/sqlite/sqlite_statement.h"

namespace loopmap::sqlite_internal {

// A cached statement in use; resets it (and its bindings) on destruction.
class StatementHandle {
 public:
  explicit StatementHandle(Statement* statement) : statement_(statement) {
    statement_->in_use = true;
  }
  StatementHandle(StatementHandle&& other) noexcept
      : statement_(std::exchange(other.statement_, nullptr)) {}
  StatementHandle(const StatementHandle&) = delete;
  StatementHandle& operator=(const StatementHandle&) = delete;
  StatementHandle& operator=(StatementHandle&&) = delete;
  ~StatementHandle() {
    if (statement_ != nullptr) {
      statement_->Reset();
      statement_->in_use = false;
    }
  }
  Statement* operator->() const { return statement_; }
  Statement& operator*() const { return *statement_; }

 private:
  Statement* statement_;
};

enum class TransactionMode {
  kDeferred,   // BEGIN: a consistent read snapshot from the first read.
  kImmediate,  // BEGIN IMMEDIATE: takes the write lock up front.
};

class Connection {
 public:
  // `flags` are sqlite3_open_v2 flags; SQLITE_OPEN_NOMUTEX is added.
  static absl::StatusOr<std::unique_ptr<Connection>> Open(const std::string& path, int flags,
                                                          int busy_timeout_ms);
  ~Connection();
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  // Runs one or more statements that return nothing needed.
  absl::Status Exec(absl::string_view sql);
  // A cached prepared statement for `sql`.
  absl::StatusOr<StatementHandle> Prepare(absl::string_view sql);
  // The first column of the first row of `sql` (e.g. a PRAGMA).
  absl::StatusOr<int64_t> QueryInt64(absl::string_view sql);
  absl::StatusOr<std::string> QueryText(absl::string_view sql);

  // BEGIN; fn(); COMMIT. On any error rolls back and returns the first error.
  absl::Status Transaction(TransactionMode mode, absl::FunctionRef<absl::Status()> fn);

  sqlite3* raw() const { return db_; }
  const std::string& path() const { return path_; }

 private:
  Connection(sqlite3* db, std::string path) : db_(db), path_(std::move(path)) {}
  void RollbackIfOpen();

  sqlite3* db_;
  std::string path_;
  absl::flat_hash_map<std::string, std::unique_ptr<Statement>> statements_;
};

}  // namespace loopmap::sqlite_internal

#endif  // LOOPMAP_STORAGE_SQLITE_SQLITE_CONNECTION_H_
