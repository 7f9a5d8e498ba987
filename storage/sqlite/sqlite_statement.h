// Statement: RAII owner of one prepared SQLite statement, with checked binds
// and column reads; and SqliteError(), which maps SQLite result codes to
// canonical absl codes (I/O and locking -> UNAVAILABLE, corruption ->
// DATA_LOSS, constraints and misuse -> INTERNAL).
//
// Column reads check the stored type: the first mismatch (e.g. NULL where a
// REAL is expected, a row written by something other than loopmap) is latched
// and reported by column_status() as DATA_LOSS naming the column.
//
// Thread-safety: none; a Statement belongs to one Connection, which is used by
// one thread at a time.
#ifndef LOOPMAP_STORAGE_SQLITE_SQLITE_STATEMENT_H_
#define LOOPMAP_STORAGE_SQLITE_SQLITE_STATEMENT_H_

#include <sqlite3.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace loopmap::sqlite_internal {

// The status for SQLite result code `rc` on `db` (nullable), prefixed by
// `context`. Never OK: call it only for a failed call.
absl::Status SqliteError(int rc, sqlite3* db, absl::string_view context);

class Statement {
 public:
  static absl::StatusOr<std::unique_ptr<Statement>> Prepare(sqlite3* db, absl::string_view sql);
  ~Statement();
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  // Parameters are 1-based, as in SQL. A failed bind is reported by Step().
  void BindInt64(int index, int64_t value);
  void BindDouble(int index, double value);
  // Text and blobs are bound without a copy (SQLITE_STATIC): the bytes must
  // outlive the statement's next Step(). A temporary string would not, so
  // binding one does not compile.
  void BindText(int index, absl::string_view value);
  void BindBlob(int index, absl::string_view value);
  void BindText(int index, const char* value) { BindText(index, absl::string_view(value)); }
  void BindText(int index, std::string&& value) = delete;
  void BindBlob(int index, std::string&& value) = delete;
  void BindNull(int index);
  void BindOptionalInt64(int index, std::optional<int64_t> value);

  // True when a row is ready, false when done.
  absl::StatusOr<bool> Step();
  // Steps a statement that returns no rows.
  absl::Status Run();
  // Ready for new bindings; clears the column status.
  void Reset();

  // Columns are 0-based. Mismatched types latch DATA_LOSS in column_status().
  bool IsNull(int column) const;
  int64_t Int64(int column);
  double Double(int column);  // REAL or INTEGER.
  std::string Text(int column);
  std::string Blob(int column);  // BLOB (or TEXT) bytes.
  std::optional<int64_t> OptionalInt64(int column);
  const absl::Status& column_status() const { return column_status_; }

  // Set by Connection while a handle is out, to catch nested reuse.
  bool in_use = false;

 private:
  Statement(sqlite3* db, sqlite3_stmt* stmt) : db_(db), stmt_(stmt) {}
  void NoteBind(int rc, int index);
  bool ExpectType(int column, int type, int alt_type);

  sqlite3* db_;
  sqlite3_stmt* stmt_;
  absl::Status bind_status_;
  absl::Status column_status_;
};

}  // namespace loopmap::sqlite_internal

#endif  // LOOPMAP_STORAGE_SQLITE_SQLITE_STATEMENT_H_
