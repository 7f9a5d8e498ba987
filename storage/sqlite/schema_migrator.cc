#include "storage/sqlite/schema_migrator.h"

#include "absl/strings/str_cat.h"
#include "base/status_macros.h"

namespace loopmap::sqlite_internal {

absl::Status MigrateSchema(Connection& db, std::span<const Migration> migrations) {
  for (size_t i = 0; i < migrations.size(); ++i) {
    if (migrations[i].version != static_cast<int>(i) + 1) {
      return absl::InternalError(absl::StrCat("migration ", migrations[i].name, " has number ",
                                              migrations[i].version, ", expected ", i + 1));
    }
  }
  const int64_t known = static_cast<int64_t>(migrations.size());
  LM_ASSIGN_OR_RETURN(const int64_t current, db.QueryInt64("PRAGMA user_version"));
  if (current > known) {
    return absl::FailedPreconditionError(
        absl::StrCat(db.path(), ": database schema version ", current,
                     " is newer than this loopmapd (knows ", known, "); upgrade loopmapd"));
  }
  if (current < 0) {
    return absl::DataLossError(
        absl::StrCat(db.path(), ": database has invalid schema version ", current));
  }
  for (int64_t version = current + 1; version <= known; ++version) {
    const Migration& migration = migrations[version - 1];
    absl::Status status = db.Transaction(TransactionMode::kImmediate, [&]() -> absl::Status {
      LM_RETURN_IF_ERROR(db.Exec(migration.sql));
      // user_version lives in the database header, written by this transaction.
      return db.Exec(absl::StrCat("PRAGMA user_version = ", version));
    });
    if (!status.ok()) {
      return absl::Status(status.code(), absl::StrCat("applying migration ", migration.name, " to ",
                                                      db.path(), ": ", status.message()));
    }
  }
  return absl::OkStatus();
}

}  // namespace loopmap::sqlite_internal
