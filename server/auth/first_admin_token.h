// The first admin token of a database: without one nobody could create the
// others. When the token store is empty, loopmapd mints an unscoped admin
// token named "admin" and writes its secret to PATH.admin-token beside the
// database (mode 0600), where `make demo` and an operator on the host read it.
#ifndef LOOPMAP_SERVER_AUTH_FIRST_ADMIN_TOKEN_H_
#define LOOPMAP_SERVER_AUTH_FIRST_ADMIN_TOKEN_H_

#include <string>

#include "absl/status/statusor.h"
#include "base/clock.h"
#include "storage/token_store.h"

namespace loopmap {

// "DB.admin-token" for the database at `db_path`.
std::string AdminTokenPath(const std::string& db_path);

// Does nothing and returns false when `tokens` holds any token (revoked ones
// too: an operator who revoked "admin" meant it). Otherwise writes the new
// secret to `secret_path` first (a temporary file made 0600 before anything
// is written, fsynced, renamed over) and then stores the token, and returns
// true: a crash in between leaves a file whose token is unknown, and the next
// start, still finding no token, writes a fresh one.
absl::StatusOr<bool> EnsureFirstAdminToken(TokenStore& tokens, const Clock& clock,
                                           const std::string& secret_path);

}  // namespace loopmap

#endif  // LOOPMAP_SERVER_AUTH_FIRST_ADMIN_TOKEN_H_
