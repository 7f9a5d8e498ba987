// SqliteTokenStore: TokenStore in the map database's `tokens` table
// (migrations/0005_tokens.sql).
//
// It opens its own connection to the same file as the SqliteMapStore (and
// migrates the schema, so it also works on its own): token reads and writes
// are rare and never wait behind a map's group commit. ":memory:" gives a
// private database, for tests.
// Thread-safety: all methods are serialised by one mutex.
#ifndef LOOPMAP_STORAGE_SQLITE_SQLITE_TOKEN_STORE_H_
#define LOOPMAP_STORAGE_SQLITE_SQLITE_TOKEN_STORE_H_

#include <memory>
#include <string>

#include "absl/synchronization/mutex.h"
#include "storage/token_store.h"

namespace loopmap {
namespace sqlite_internal {
class Connection;
}

class SqliteTokenStore final : public TokenStore {
 public:
  static absl::StatusOr<std::unique_ptr<SqliteTokenStore>> Open(const std::string& path,
                                                                int busy_timeout_ms = 5000);
  ~SqliteTokenStore() override;

  absl::Status AddToken(const TokenRecord& token, const std::string& secret_sha256) override;
  absl::StatusOr<TokenRecord> FindToken(const std::string& secret_sha256) override;
  absl::StatusOr<std::vector<TokenRecord>> ListTokens() override;
  absl::Status RevokeToken(const std::string& name, int64_t at_micros) override;
  absl::StatusOr<int64_t> CountTokens() override;

 private:
  explicit SqliteTokenStore(std::unique_ptr<sqlite_internal::Connection> db);

  absl::Mutex mu_;
  std::unique_ptr<sqlite_internal::Connection> db_ ABSL_PT_GUARDED_BY(mu_);
};

}  // namespace loopmap

#endif  // LOOPMAP_STORAGE_SQLITE_SQLITE_TOKEN_STORE_H_
