#include "storage/sqlite/sqlite_connection.h"

#include <utility>

#include "absl/strings/str_cat.h"

namespace loopmap::sqlite_internal {

absl::StatusOr<std::unique_ptr<Connection>> Connection::Open(const std::string& path, int flags,
                                                             int busy_timeout_ms) {
  sqlite3* db = nullptr;
  const int rc = sqlite3_open_v2(path.c_str(), &db, flags | SQLITE_OPEN_NOMUTEX, nullptr);
  if (rc != SQLITE_OK) {
    absl::Status status = SqliteError(rc, db, absl::StrCat("open database \"", path, "\""));
    sqlite3_close_v2(db);
    return status;
  }
  sqlite3_extended_result_codes(db, 1);
  sqlite3_busy_timeout(db, busy_timeout_ms);
  return std::unique_ptr<Connection>(new Connection(db, path));
}

Connection::~Connection() {
  statements_.clear();  // Finalize before closing.
  sqlite3_close_v2(db_);
}

absl::Status Connection::Exec(absl::string_view sql) {
  const std::string text(sql);
  char* error = nullptr;
  const int rc = sqlite3_exec(db_, text.c_str(), nullptr, nullptr, &error);
  if (rc == SQLITE_OK) return absl::OkStatus();
  sqlite3_free(error);
  return SqliteError(rc, db_, absl::StrCat("\"", sql.substr(0, 80), "\" on ", path_));
}

absl::StatusOr<StatementHandle> Connection::Prepare(absl::string_view sql) {
  auto it = statements_.find(sql);
  if (it == statements_.end()) {
    absl::StatusOr<std::unique_ptr<Statement>> statement = Statement::Prepare(db_, sql);
    if (!statement.ok()) return statement.status();
    it = statements_.emplace(std::string(sql), *std::move(statement)).first;
  }
  if (it->second->in_use) {
    return absl::InternalError(absl::StrCat("statement reused while in use: \"", sql, "\""));
  }
  return StatementHandle(it->second.get());
}

absl::StatusOr<int64_t> Connection::QueryInt64(absl::string_view sql) {
  absl::StatusOr<StatementHandle> statement = Prepare(sql);
  if (!statement.ok()) return statement.status();
  absl::StatusOr<bool> row = (*statement)->Step();
  if (!row.ok()) return row.status();
  if (!*row) return absl::InternalError(absl::StrCat("no row from \"", sql, "\""));
  const int64_t value = (*statement)->Int64(0);
  if (!(*statement)->column_status().ok()) return (*statement)->column_status();
  return value;
}

absl::StatusOr<std::string> Connection::QueryText(absl::string_view sql) {
  absl::StatusOr<StatementHandle> statement = Prepare(sql);
  if (!statement.ok()) return statement.status();
  absl::StatusOr<bool> row = (*statement)->Step();
  if (!row.ok()) return row.status();
  if (!*row) return absl::InternalError(absl::StrCat("no row from \"", sql, "\""));
  std::string value = (*statement)->Text(0);
  if (!(*statement)->column_status().ok()) return (*statement)->column_status();
  return value;
}

void Connection::RollbackIfOpen() {
  // After some errors (e.g. SQLITE_FULL) SQLite has already rolled back.
  if (sqlite3_get_autocommit(db_) == 0) {
    sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }
}

absl::Status Connection::Transaction(TransactionMode mode, absl::FunctionRef<absl::Status()> fn) {
  absl::Status status =
      Exec(mode == TransactionMode::kImmediate ? "BEGIN IMMEDIATE" : "BEGIN DEFERRED");
  if (!status.ok()) return status;
  status = fn();
  if (status.ok()) status = Exec("COMMIT");
  if (!status.ok()) RollbackIfOpen();
  return status;
}

}  // namespace loopmap::sqlite_internal
