// TokenStore: durable storage of loopmapd's bearer tokens.
//
// A token is stored by the SHA-256 of its secret, never the secret, under a
// unique name that the audit records as the actor of what the token does.
// Roles and scopes are opaque text here; server/auth/access_policy.h gives
// them meaning. Same guarantees as MapStore: a call that returns OK is durable,
// one that fails changed nothing.
// Thread-safety: implementations are safe to call from several threads.
#ifndef LOOPMAP_STORAGE_TOKEN_STORE_H_
#define LOOPMAP_STORAGE_TOKEN_STORE_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace loopmap {

struct TokenRecord {
  std::string name;
  std::string role;                     // "robot", "operator" or "admin".
  std::optional<std::string> map_name;  // Absent: every map.
  int64_t created_micros = 0;
  std::optional<int64_t> expires_micros;
  std::optional<int64_t> revoked_micros;
};

class TokenStore {
 public:
  virtual ~TokenStore() = default;

  // Stores `token` under `secret_sha256` (64 lowercase hex digits).
  // ALREADY_EXISTS naming the name when a token of that name exists (revoked
  // ones too: a name is never reused, so the audit's actors stay unambiguous);
  // INVALID_ARGUMENT naming the field for an empty name, an unknown role, an
  // empty map name or a malformed hash.
  virtual absl::Status AddToken(const TokenRecord& token, const std::string& secret_sha256) = 0;
  // The token stored under `secret_sha256`; NOT_FOUND when there is none.
  // Revoked and expired tokens are returned as stored: the caller decides.
  virtual absl::StatusOr<TokenRecord> FindToken(const std::string& secret_sha256) = 0;
  // Every token, revoked ones included, by name.
  virtual absl::StatusOr<std::vector<TokenRecord>> ListTokens() = 0;
  // Sets revoked_micros; NOT_FOUND naming the name when there is no such
  // token, FAILED_PRECONDITION when it is already revoked.
  virtual absl::Status RevokeToken(const std::string& name, int64_t at_micros) = 0;
  virtual absl::StatusOr<int64_t> CountTokens() = 0;
};

}  // namespace loopmap

#endif  // LOOPMAP_STORAGE_TOKEN_STORE_H_
