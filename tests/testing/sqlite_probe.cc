#include "tests/testing/sqlite_probe.h"

#include <sqlite3.h>

#include <memory>

#include "absl/strings/str_cat.h"

namespace loopmap::testing {
namespace {

struct CloseDb {
  void operator()(sqlite3* db) const { sqlite3_close_v2(db); }
};
struct FinalizeStatement {
  void operator()(sqlite3_stmt* s) const { sqlite3_finalize(s); }
};
using Db = std::unique_ptr<sqlite3, CloseDb>;
using Statement = std::unique_ptr<sqlite3_stmt, FinalizeStatement>;

absl::StatusOr<Db> OpenReadOnly(const std::filesystem::path& path) {
  sqlite3* raw = nullptr;
  const int rc = sqlite3_open_v2(path.c_str(), &raw, SQLITE_OPEN_READONLY, nullptr);
  Db db(raw);
  if (rc != SQLITE_OK) {
    return absl::UnavailableError(absl::StrCat("open ", path.string(), ": ",
                                               raw != nullptr ? sqlite3_errmsg(raw) : "no memory"));
  }
  sqlite3_busy_timeout(db.get(), 10'000);
  return db;
}

absl::StatusOr<Statement> Prepare(sqlite3* db, const std::string& sql) {
  sqlite3_stmt* raw = nullptr;
  if (sqlite3_prepare_v2(db, sql.c_str(), -1, &raw, nullptr) != SQLITE_OK) {
    return absl::InvalidArgumentError(absl::StrCat("prepare \"", sql, "\": ", sqlite3_errmsg(db)));
  }
  return Statement(raw);
}

}  // namespace

absl::StatusOr<std::string> IntegrityCheck(const std::filesystem::path& path) {
  absl::StatusOr<Db> db = OpenReadOnly(path);
  if (!db.ok()) return db.status();
  absl::StatusOr<Statement> s = Prepare(db->get(), "PRAGMA integrity_check");
  if (!s.ok()) return s.status();
  std::string rows;
  int rc;
  while ((rc = sqlite3_step(s->get())) == SQLITE_ROW) {
    if (!rows.empty()) rows += "\n";
    const unsigned char* text = sqlite3_column_text(s->get(), 0);
    rows += text != nullptr ? reinterpret_cast<const char*>(text) : "";
  }
  if (rc != SQLITE_DONE) {
    return absl::DataLossError(absl::StrCat("integrity_check: ", sqlite3_errmsg(db->get())));
  }
  return rows;
}

absl::StatusOr<int64_t> QueryInt64(const std::filesystem::path& path, const std::string& sql) {
  absl::StatusOr<Db> db = OpenReadOnly(path);
  if (!db.ok()) return db.status();
  absl::StatusOr<Statement> s = Prepare(db->get(), sql);
  if (!s.ok()) return s.status();
  const int rc = sqlite3_step(s->get());
  if (rc != SQLITE_ROW) {
    return absl::NotFoundError(
        absl::StrCat("\"", sql, "\" returned no row: ", sqlite3_errmsg(db->get())));
  }
  return sqlite3_column_int64(s->get(), 0);
}

}  // namespace loopmap::testing
