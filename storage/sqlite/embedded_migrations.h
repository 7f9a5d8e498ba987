// The schema migrations compiled into the binary from migrations/*.sql.
//
// Migration N turns a database at schema version N-1 into version N; the list
// is numbered 1, 2, 3... without gaps (the build checks it). Immutable data, safe
// to read from any thread.
#ifndef LOOPMAP_STORAGE_SQLITE_EMBEDDED_MIGRATIONS_H_
#define LOOPMAP_STORAGE_SQLITE_EMBEDDED_MIGRATIONS_H_

#include <span>

#include "absl/strings/string_view.h"

namespace loopmap::sqlite_internal {

struct Migration {
  int version;            // The user_version the database has after it.
  const char* name;       // File name, e.g. "0001_initial.sql".
  absl::string_view sql;  // One or more statements.
};

// In order of version, from 1.
std::span<const Migration> EmbeddedMigrations();

}  // namespace loopmap::sqlite_internal

#endif  // LOOPMAP_STORAGE_SQLITE_EMBEDDED_MIGRATIONS_H_
