#include "storage/sqlite/sqlite_token_store.h"

#include <sqlite3.h>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "base/status_macros.h"
#include "storage/sqlite/embedded_migrations.h"
#include "storage/sqlite/schema_migrator.h"
#include "storage/sqlite/sqlite_connection.h"

namespace loopmap {

using sqlite_internal::Connection;
using sqlite_internal::StatementHandle;
using sqlite_internal::TransactionMode;

namespace {

constexpr char kColumns[] = "name, role, map_name, created_micros, expires_micros, revoked_micros";

TokenRecord ReadToken(sqlite_internal::Statement& s) {
  TokenRecord token;
  token.name = s.Text(0);
  token.role = s.Text(1);
  if (!s.IsNull(2)) token.map_name = s.Text(2);
  token.created_micros = s.Int64(3);
  token.expires_micros = s.OptionalInt64(4);
  token.revoked_micros = s.OptionalInt64(5);
  return token;
}

bool IsSha256Hex(const std::string& hash) {
  if (hash.size() != 64) return false;
  for (char c : hash) {
    if (!absl::ascii_isdigit(c) && !(c >= 'a' && c <= 'f')) return false;
  }
  return true;
}

absl::Status CheckToken(const TokenRecord& token, const std::string& secret_sha256) {
  if (token.name.empty()) return absl::InvalidArgumentError("token.name is empty");
  if (token.role != "robot" && token.role != "operator" && token.role != "admin") {
    return absl::InvalidArgumentError(
        absl::StrCat("token.role must be robot, operator or admin, got \"", token.role, "\""));
  }
  if (token.map_name.has_value() && token.map_name->empty()) {
    return absl::InvalidArgumentError("token.map_name is empty (absent means every map)");
  }
  if (!IsSha256Hex(secret_sha256)) {
    return absl::InvalidArgumentError("secret_sha256 must be 64 lowercase hex digits");
  }
  return absl::OkStatus();
}

}  // namespace

SqliteTokenStore::SqliteTokenStore(std::unique_ptr<Connection> db) : db_(std::move(db)) {}
SqliteTokenStore::~SqliteTokenStore() = default;

absl::StatusOr<std::unique_ptr<SqliteTokenStore>> SqliteTokenStore::Open(const std::string& path,
                                                                         int busy_timeout_ms) {
  LM_ASSIGN_OR_RETURN(
      std::unique_ptr<Connection> db,
      Connection::Open(path, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, busy_timeout_ms));
  // Token writes are rare: every one is fsynced.
  LM_RETURN_IF_ERROR(db->Exec("PRAGMA synchronous = FULL"));
  LM_RETURN_IF_ERROR(sqlite_internal::MigrateSchema(*db, sqlite_internal::EmbeddedMigrations()));
  return std::unique_ptr<SqliteTokenStore>(new SqliteTokenStore(std::move(db)));
}

absl::Status SqliteTokenStore::AddToken(const TokenRecord& token,
                                        const std::string& secret_sha256) {
  LM_RETURN_IF_ERROR(CheckToken(token, secret_sha256));
  absl::MutexLock lock(&mu_);
  Connection& db = *db_;
  return db.Transaction(TransactionMode::kImmediate, [&]() -> absl::Status {
    LM_ASSIGN_OR_RETURN(StatementHandle find,
                        db.Prepare("SELECT COUNT(*) FROM tokens WHERE name = ?1"));
    find->BindText(1, token.name);
    LM_ASSIGN_OR_RETURN(bool row, find->Step());
    if (row && find->Int64(0) > 0) {
      return absl::AlreadyExistsError(
          absl::StrCat("token.name: a token named \"", token.name, "\" already exists"));
    }
    LM_ASSIGN_OR_RETURN(
        StatementHandle insert,
        db.Prepare(absl::StrCat("INSERT INTO tokens (", kColumns,
                                ", secret_sha256) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)")));
    insert->BindText(1, token.name);
    insert->BindText(2, token.role);
    if (token.map_name.has_value()) {
      insert->BindText(3, *token.map_name);
    } else {
      insert->BindNull(3);
    }
    insert->BindInt64(4, token.created_micros);
    insert->BindOptionalInt64(5, token.expires_micros);
    insert->BindOptionalInt64(6, token.revoked_micros);
    insert->BindText(7, secret_sha256);
    return insert->Run();
  });
}

absl::StatusOr<TokenRecord> SqliteTokenStore::FindToken(const std::string& secret_sha256) {
  absl::MutexLock lock(&mu_);
  LM_ASSIGN_OR_RETURN(
      StatementHandle s,
      db_->Prepare(absl::StrCat("SELECT ", kColumns, " FROM tokens WHERE secret_sha256 = ?1")));
  s->BindText(1, secret_sha256);
  LM_ASSIGN_OR_RETURN(bool row, s->Step());
  if (!row) return absl::NotFoundError("no such token");
  return ReadToken(*s);
}

absl::StatusOr<std::vector<TokenRecord>> SqliteTokenStore::ListTokens() {
  absl::MutexLock lock(&mu_);
  LM_ASSIGN_OR_RETURN(StatementHandle s, db_->Prepare(absl::StrCat("SELECT ", kColumns,
                                                                   " FROM tokens ORDER BY name")));
  std::vector<TokenRecord> tokens;
  for (;;) {
    LM_ASSIGN_OR_RETURN(bool row, s->Step());
    if (!row) break;
    tokens.push_back(ReadToken(*s));
  }
  return tokens;
}

absl::Status SqliteTokenStore::RevokeToken(const std::string& name, int64_t at_micros) {
  absl::MutexLock lock(&mu_);
  Connection& db = *db_;
  return db.Transaction(TransactionMode::kImmediate, [&]() -> absl::Status {
    LM_ASSIGN_OR_RETURN(StatementHandle find,
                        db.Prepare("SELECT revoked_micros FROM tokens WHERE name = ?1"));
    find->BindText(1, name);
    LM_ASSIGN_OR_RETURN(bool row, find->Step());
    if (!row) return absl::NotFoundError(absl::StrCat("name: no token named \"", name, "\""));
    if (!find->IsNull(0)) {
      return absl::FailedPreconditionError(absl::StrCat("token \"", name, "\" is already revoked"));
    }
    LM_ASSIGN_OR_RETURN(StatementHandle update,
                        db.Prepare("UPDATE tokens SET revoked_micros = ?2 WHERE name = ?1"));
    update->BindText(1, name);
    update->BindInt64(2, at_micros);
    return update->Run();
  });
}

absl::StatusOr<int64_t> SqliteTokenStore::CountTokens() {
  absl::MutexLock lock(&mu_);
  return db_->QueryInt64("SELECT COUNT(*) FROM tokens");
}

}  // namespace loopmap
