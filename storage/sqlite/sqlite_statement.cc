#include "storage/sqlite/sqlite_statement.h"

#include <utility>

#include "absl/strings/str_cat.h"

namespace loopmap::sqlite_internal {

absl::Status SqliteError(int rc, sqlite3* db, absl::string_view context) {
  // The connection's message is more specific than sqlite3_errstr() when it
  // still describes this failure (e.g. which constraint failed).
  const char* detail = sqlite3_errstr(rc);
  if (db != nullptr && (sqlite3_extended_errcode(db) & 0xff) == (rc & 0xff))
    detail = sqlite3_errmsg(db);
  std::string message = absl::StrCat(context, ": ", detail, " (sqlite code ", rc, ")");
  switch (rc & 0xff) {
    case SQLITE_BUSY:
    case SQLITE_LOCKED:
    case SQLITE_IOERR:
    case SQLITE_FULL:
    case SQLITE_CANTOPEN:
    case SQLITE_PROTOCOL:
    case SQLITE_READONLY:
    case SQLITE_NOMEM:
    case SQLITE_INTERRUPT:
    case SQLITE_NOLFS:
    case SQLITE_AUTH:
    case SQLITE_PERM:
      return absl::UnavailableError(std::move(message));
    case SQLITE_CORRUPT:
    case SQLITE_NOTADB:
    case SQLITE_FORMAT:
      return absl::DataLossError(std::move(message));
    default:  // SQLITE_CONSTRAINT, SQLITE_ERROR, SQLITE_MISUSE, SQLITE_RANGE...
      return absl::InternalError(std::move(message));
  }
}

absl::StatusOr<std::unique_ptr<Statement>> Statement::Prepare(sqlite3* db, absl::string_view sql) {
  sqlite3_stmt* stmt = nullptr;
  const int rc = sqlite3_prepare_v3(db, sql.data(), static_cast<int>(sql.size()),
                                    SQLITE_PREPARE_PERSISTENT, &stmt, nullptr);
  if (rc != SQLITE_OK) {
    sqlite3_finalize(stmt);
    return SqliteError(rc, db, absl::StrCat("prepare \"", sql.substr(0, 80), "\""));
  }
  if (stmt == nullptr) return absl::InternalError(absl::StrCat("empty statement \"", sql, "\""));
  return std::unique_ptr<Statement>(new Statement(db, stmt));
}

Statement::~Statement() { sqlite3_finalize(stmt_); }

void Statement::NoteBind(int rc, int index) {
  if (rc != SQLITE_OK && bind_status_.ok()) {
    bind_status_ = SqliteError(
        rc, db_, absl::StrCat("bind parameter ", index, " of \"", sqlite3_sql(stmt_), "\""));
  }
}

void Statement::BindInt64(int index, int64_t value) {
  NoteBind(sqlite3_bind_int64(stmt_, index, value), index);
}
void Statement::BindDouble(int index, double value) {
  NoteBind(sqlite3_bind_double(stmt_, index, value), index);
}
void Statement::BindText(int index, absl::string_view value) {
  NoteBind(
      sqlite3_bind_text64(stmt_, index, value.data(), value.size(), SQLITE_STATIC, SQLITE_UTF8),
      index);
}
void Statement::BindBlob(int index, absl::string_view value) {
  // A zero-length blob must still be a BLOB, not NULL: data() may be null.
  static const char kEmpty = 0;
  NoteBind(sqlite3_bind_blob64(stmt_, index, value.empty() ? &kEmpty : value.data(), value.size(),
                               SQLITE_STATIC),
           index);
}
void Statement::BindNull(int index) { NoteBind(sqlite3_bind_null(stmt_, index), index); }
void Statement::BindOptionalInt64(int index, std::optional<int64_t> value) {
  if (value.has_value()) {
    BindInt64(index, *value);
  } else {
    BindNull(index);
  }
}

absl::StatusOr<bool> Statement::Step() {
  if (!bind_status_.ok()) return bind_status_;
  const int rc = sqlite3_step(stmt_);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  return SqliteError(
      rc, db_, absl::StrCat("step \"", absl::string_view(sqlite3_sql(stmt_)).substr(0, 80), "\""));
}

absl::Status Statement::Run() {
  absl::StatusOr<bool> row = Step();
  if (!row.ok()) return row.status();
  if (*row)
    return absl::InternalError(absl::StrCat("unexpected row from \"", sqlite3_sql(stmt_), "\""));
  return absl::OkStatus();
}

void Statement::Reset() {
  sqlite3_reset(stmt_);
  sqlite3_clear_bindings(stmt_);
  bind_status_ = absl::OkStatus();
  column_status_ = absl::OkStatus();
}

bool Statement::IsNull(int column) const {
  return sqlite3_column_type(stmt_, column) == SQLITE_NULL;
}

bool Statement::ExpectType(int column, int type, int alt_type) {
  const int actual = sqlite3_column_type(stmt_, column);
  if (actual == type || actual == alt_type) return true;
  if (column_status_.ok()) {
    static constexpr const char* kNames[] = {"?", "INTEGER", "REAL", "TEXT", "BLOB", "NULL"};
    column_status_ = absl::DataLossError(
        absl::StrCat("column ", sqlite3_column_name(stmt_, column), " holds ",
                     kNames[actual >= 1 && actual <= 5 ? actual : 0], ", expected ", kNames[type]));
  }
  return false;
}

int64_t Statement::Int64(int column) {
  if (!ExpectType(column, SQLITE_INTEGER, SQLITE_INTEGER)) return 0;
  return sqlite3_column_int64(stmt_, column);
}

double Statement::Double(int column) {
  if (!ExpectType(column, SQLITE_FLOAT, SQLITE_INTEGER)) return 0.0;
  return sqlite3_column_double(stmt_, column);
}

std::string Statement::Text(int column) {
  if (!ExpectType(column, SQLITE_TEXT, SQLITE_TEXT)) return {};
  const auto* text = reinterpret_cast<const char*>(sqlite3_column_text(stmt_, column));
  return std::string(text == nullptr ? "" : text,
                     static_cast<size_t>(sqlite3_column_bytes(stmt_, column)));
}

std::string Statement::Blob(int column) {
  if (!ExpectType(column, SQLITE_BLOB, SQLITE_TEXT)) return {};
  const void* data = sqlite3_column_blob(stmt_, column);
  const int size = sqlite3_column_bytes(stmt_, column);
  if (data == nullptr || size == 0) return {};
  return std::string(static_cast<const char*>(data), static_cast<size_t>(size));
}

std::optional<int64_t> Statement::OptionalInt64(int column) {
  if (IsNull(column)) return std::nullopt;
  return Int64(column);
}

}  // namespace loopmap::sqlite_internal
