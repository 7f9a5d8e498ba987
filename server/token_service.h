// TokenServiceImpl: the gRPC face of token management (an unscoped admin
// token for every call). CreateToken returns the secret once; only its
// SHA-256 is stored.
// Thread-safety: gRPC calls every method from its own threads; the store is
// thread-safe.
#ifndef LOOPMAP_SERVER_TOKEN_SERVICE_H_
#define LOOPMAP_SERVER_TOKEN_SERVICE_H_

#include "base/clock.h"
#include "loopmap/v1/map_service.grpc.pb.h"
#include "server/auth/call_authorizer.h"
#include "storage/token_store.h"

namespace loopmap {

class TokenServiceImpl final : public v1::TokenService::Service {
 public:
  // All three must outlive the service.
  TokenServiceImpl(TokenStore* tokens, const CallAuthorizer* auth, const Clock* clock)
      : tokens_(tokens), auth_(auth), clock_(clock) {}

  grpc::Status CreateToken(grpc::ServerContext*, const v1::CreateTokenRequest*,
                           v1::CreateTokenResponse*) override;
  grpc::Status ListTokens(grpc::ServerContext*, const v1::ListTokensRequest*,
                          v1::ListTokensResponse*) override;
  grpc::Status RevokeToken(grpc::ServerContext*, const v1::RevokeTokenRequest*,
                           v1::RevokeTokenResponse*) override;

 private:
  TokenStore* const tokens_;
  const CallAuthorizer* const auth_;
  const Clock* const clock_;
};

v1::TokenInfo ToProto(const TokenRecord& token);

}  // namespace loopmap

#endif  // LOOPMAP_SERVER_TOKEN_SERVICE_H_
