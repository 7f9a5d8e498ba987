// CallAuthorizer: who is calling, and may they?
//
// Every handler of loopmapd's services starts with Authorize(context, action,
// map): the `authorization: Bearer TOKEN` metadata is looked up by its
// SHA-256 in the TokenStore and the token's role and scope are checked by the
// access policy. gRPC 1.51's server interceptors cannot end a call with a
// status of their own (they can only cancel it), and a token's map scope needs
// the map the request names, which only the handler has read; so the check is
// the handler's first statement, and map_service_test calls every method of
// both services without a token to prove none is left out.
//
// With no TokenStore (loopmapd --no-auth) every call is the anonymous admin
// "" and Authorize always succeeds.
// Thread-safety: safe from gRPC's threads (the store is thread-safe).
#ifndef LOOPMAP_SERVER_AUTH_CALL_AUTHORIZER_H_
#define LOOPMAP_SERVER_AUTH_CALL_AUTHORIZER_H_

#include <optional>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "base/clock.h"
#include "grpcpp/server_context.h"
#include "grpcpp/support/status.h"
#include "server/auth/access_policy.h"
#include "storage/token_store.h"

namespace loopmap {

class CallAuthorizer {
 public:
  // `tokens` null: auth off. Both must outlive the authorizer.
  CallAuthorizer(TokenStore* tokens, const Clock* clock) : tokens_(tokens), clock_(clock) {}

  bool enabled() const { return tokens_ != nullptr; }
  // The tokens it checks against (null when auth is off), for the handlers
  // that change them (deleting a map revokes the tokens scoped to it).
  TokenStore* tokens() const { return tokens_; }
  const Clock* clock() const { return clock_; }

  // The principal the `authorization` metadata value names (absent when the
  // call carried none). UNAUTHENTICATED for no metadata, anything but
  // "Bearer SECRET", an unknown secret, or a revoked or expired token;
  // UNAVAILABLE/INTERNAL when the store cannot answer.
  absl::StatusOr<Principal> Authenticate(std::optional<absl::string_view> authorization) const;
  absl::StatusOr<Principal> Authenticate(const grpc::ServerContextBase& context) const;

  // Authenticate, then the policy's Authorize(principal, action, map).
  absl::StatusOr<Principal> Authorize(const grpc::ServerContextBase& context, Action action,
                                      absl::string_view map) const;
  // Authorize's verdict as the status a handler returns when it is not OK.
  grpc::Status Check(const grpc::ServerContextBase& context, Action action,
                     absl::string_view map) const;

 private:
  TokenStore* const tokens_;
  const Clock* const clock_;
};

}  // namespace loopmap

#endif  // LOOPMAP_SERVER_AUTH_CALL_AUTHORIZER_H_
