#include "server/auth/call_authorizer.h"

#include <string>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "base/status_macros.h"
#include "server/auth/token_secret.h"

namespace loopmap {

absl::StatusOr<Principal> CallAuthorizer::Authenticate(
    std::optional<absl::string_view> authorization) const {
  if (!enabled()) return Principal{.name = "", .role = Role::kAdmin, .map = std::nullopt};
  if (!authorization.has_value()) {
    return absl::UnauthenticatedError(
        "no authorization metadata: send 'authorization: Bearer TOKEN' (loopmap --token, "
        "--token-file or LOOPMAP_TOKEN)");
  }
  constexpr absl::string_view kBearer = "Bearer ";
  if (!absl::StartsWith(*authorization, kBearer) || authorization->size() == kBearer.size()) {
    return absl::UnauthenticatedError("authorization metadata is not 'Bearer TOKEN'");
  }
  const absl::string_view secret = authorization->substr(kBearer.size());
  absl::StatusOr<TokenRecord> token = tokens_->FindToken(Sha256Hex(secret));
  if (absl::IsNotFound(token.status())) {
    return absl::UnauthenticatedError("unknown token");
  }
  LM_RETURN_IF_ERROR(token.status());
  if (token->revoked_micros.has_value()) {
    return absl::UnauthenticatedError(absl::StrCat("token \"", token->name, "\" is revoked"));
  }
  if (token->expires_micros.has_value() && *token->expires_micros <= clock_->NowMicros()) {
    return absl::UnauthenticatedError(absl::StrCat("token \"", token->name, "\" has expired"));
  }
  LM_ASSIGN_OR_RETURN(const Role role, ParseRole(token->role, "stored token role"));
  return Principal{.name = token->name, .role = role, .map = token->map_name};
}

absl::StatusOr<Principal> CallAuthorizer::Authenticate(
    const grpc::ServerContextBase& context) const {
  if (!enabled()) return Authenticate(std::nullopt);
  const auto& metadata = context.client_metadata();
  auto it = metadata.find("authorization");
  if (it == metadata.end()) return Authenticate(std::nullopt);
  return Authenticate(absl::string_view(it->second.data(), it->second.size()));
}

absl::StatusOr<Principal> CallAuthorizer::Authorize(const grpc::ServerContextBase& context,
                                                    Action action, absl::string_view map) const {
  LM_ASSIGN_OR_RETURN(Principal principal, Authenticate(context));
  LM_RETURN_IF_ERROR(loopmap::Authorize(principal, action, map));
  return principal;
}

grpc::Status CallAuthorizer::Check(const grpc::ServerContextBase& context, Action action,
                                   absl::string_view map) const {
  absl::StatusOr<Principal> principal = Authorize(context, action, map);
  if (principal.ok()) return grpc::Status::OK;
  return grpc::Status(static_cast<grpc::StatusCode>(principal.status().code()),
                      std::string(principal.status().message()));
}

}  // namespace loopmap
