// MigrateSchema: brings a database to the newest schema this binary knows.
//
// The schema version is PRAGMA user_version. Each pending migration runs in its
// own BEGIN IMMEDIATE transaction together with the user_version bump, so a
// crash or error leaves the database at the last fully applied version.
// A database newer than every migration given is refused (FAILED_PRECONDITION):
// an old loopmapd must not write rows a newer schema would misread.
#ifndef LOOPMAP_STORAGE_SQLITE_SCHEMA_MIGRATOR_H_
#define LOOPMAP_STORAGE_SQLITE_SCHEMA_MIGRATOR_H_

#include <span>

#include "absl/status/status.h"
#include "storage/sqlite/embedded_migrations.h"
#include "storage/sqlite/sqlite_connection.h"

namespace loopmap::sqlite_internal {

// `migrations` must be numbered 1..N in order (INTERNAL otherwise).
absl::Status MigrateSchema(Connection& db, std::span<const Migration> migrations);

}  // namespace loopmap::sqlite_internal

#endif  // LOOPMAP_STORAGE_SQLITE_SCHEMA_MIGRATOR_H_
