#include "server/token_service.h"

#include <limits>

#include "absl/strings/str_cat.h"
#include "server/auth/token_secret.h"
#include "server/map_service.h"

namespace loopmap {

v1::TokenInfo ToProto(const TokenRecord& token) {
  v1::TokenInfo info;
  info.set_name(token.name);
  info.set_role(token.role);
  info.set_map(token.map_name.value_or(""));
  info.set_created_micros(token.created_micros);
  info.set_expires_micros(token.expires_micros.value_or(0));
  info.set_revoked_micros(token.revoked_micros.value_or(0));
  return info;
}

grpc::Status TokenServiceImpl::CreateToken(grpc::ServerContext* context,
                                           const v1::CreateTokenRequest* request,
                                           v1::CreateTokenResponse* response) {
  if (grpc::Status denied = auth_->Check(*context, Action::kManageTokens, ""); !denied.ok()) {
    return denied;
  }
  if (absl::StatusOr<Role> role = ParseRole(request->role()); !role.ok()) {
    return ToGrpc(role.status());
  }
  // A century at most keeps now + expiry far from overflowing.
  constexpr int64_t kMaxExpiresInS = int64_t{100} * 365 * 24 * 3600;
  if (request->expires_in_s() < 0 || request->expires_in_s() > kMaxExpiresInS) {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                        absl::StrCat("expires_in_s must be in [0, ", kMaxExpiresInS, "], got ",
                                     request->expires_in_s()));
  }
  absl::StatusOr<std::string> secret = NewTokenSecret();
  if (!secret.ok()) return ToGrpc(secret.status());
  TokenRecord token;
  token.name = request->name();
  token.role = request->role();
  if (!request->map().empty()) token.map_name = request->map();
  token.created_micros = clock_->NowMicros();
  if (request->expires_in_s() > 0) {
    token.expires_micros = token.created_micros + request->expires_in_s() * 1'000'000;
  }
  if (absl::Status added = tokens_->AddToken(token, Sha256Hex(*secret)); !added.ok()) {
    return ToGrpc(added);
  }
  *response->mutable_token() = ToProto(token);
  response->set_secret(*secret);
  return grpc::Status::OK;
}

grpc::Status TokenServiceImpl::ListTokens(grpc::ServerContext* context,
                                          const v1::ListTokensRequest*,
                                          v1::ListTokensResponse* response) {
  if (grpc::Status denied = auth_->Check(*context, Action::kManageTokens, ""); !denied.ok()) {
    return denied;
  }
  absl::StatusOr<std::vector<TokenRecord>> tokens = tokens_->ListTokens();
  if (!tokens.ok()) return ToGrpc(tokens.status());
  for (const TokenRecord& token : *tokens) *response->add_tokens() = ToProto(token);
  return grpc::Status::OK;
}

grpc::Status TokenServiceImpl::RevokeToken(grpc::ServerContext* context,
                                           const v1::RevokeTokenRequest* request,
                                           v1::RevokeTokenResponse* response) {
  if (grpc::Status denied = auth_->Check(*context, Action::kManageTokens, ""); !denied.ok()) {
    return denied;
  }
  if (request->name().empty()) {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "name is empty");
  }
  if (absl::Status revoked = tokens_->RevokeToken(request->name(), clock_->NowMicros());
      !revoked.ok()) {
    return ToGrpc(revoked);
  }
  absl::StatusOr<std::vector<TokenRecord>> tokens = tokens_->ListTokens();
  if (!tokens.ok()) return ToGrpc(tokens.status());
  for (const TokenRecord& token : *tokens) {
    if (token.name == request->name()) *response->mutable_token() = ToProto(token);
  }
  return grpc::Status::OK;
}

}  // namespace loopmap
