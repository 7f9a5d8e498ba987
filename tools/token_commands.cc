// loopmap token: an admin's management of loopmapd's bearer tokens.
//
//   loopmap token create --name N --role robot|operator|admin [--map M]
//                        [--expires-in-s S] [--json]
//   loopmap token list [--json]
//   loopmap token revoke NAME
//
// `create` prints the secret once, on stdout alone (text mode), so
// `loopmap token create ... > robot.token` gives a file for --token-file.
#include <cstdio>
#include <memory>
#include <string>

#include "base/status_macros.h"
#include "tools/commands.h"
#include "tools/json_convert.h"

namespace loopmap {
namespace {

struct CreateFlags {
  std::string name;
  std::string role;
  std::string map;
  int64_t expires_in_s = 0;
  bool json = false;
};

absl::Status RunCreate(MapClient& client, const CreateFlags& flags) {
  v1::CreateTokenRequest request;
  request.set_name(flags.name);
  request.set_role(flags.role);
  request.set_map(flags.map);
  request.set_expires_in_s(flags.expires_in_s);
  LM_ASSIGN_OR_RETURN(v1::CreateTokenResponse response, client.CreateToken(request));
  if (flags.json) {
    nlohmann::json out = ToJson(response.token());
    out["secret"] = response.secret();
    PrintJson(out);
    return absl::OkStatus();
  }
  std::printf("%s\n", response.secret().c_str());
  std::fprintf(
      stderr, "token \"%s\" (role %s, %s) created; the secret above is shown once\n",
      response.token().name().c_str(), response.token().role().c_str(),
      response.token().map().empty() ? "every map" : ("map " + response.token().map()).c_str());
  return absl::OkStatus();
}

struct ListFlags {
  bool json = false;
};

absl::Status RunList(MapClient& client, const ListFlags& flags) {
  LM_ASSIGN_OR_RETURN(std::vector<v1::TokenInfo> tokens, client.ListTokens());
  if (flags.json) {
    nlohmann::json out = nlohmann::json::array();
    for (const v1::TokenInfo& token : tokens) out.push_back(ToJson(token));
    PrintJson(out);
    return absl::OkStatus();
  }
  std::printf("%-24s %-9s %-16s %s\n", "name", "role", "map", "state");
  for (const v1::TokenInfo& token : tokens) {
    const char* state = token.revoked_micros() != 0   ? "revoked"
                        : token.expires_micros() != 0 ? "expires"
                                                      : "active";
    std::printf("%-24s %-9s %-16s %s\n", token.name().c_str(), token.role().c_str(),
                token.map().empty() ? "*" : token.map().c_str(), state);
  }
  return absl::OkStatus();
}

struct RevokeFlags {
  std::string name;
};

absl::Status RunRevoke(MapClient& client, const RevokeFlags& flags) {
  LM_ASSIGN_OR_RETURN(v1::TokenInfo token, client.RevokeToken(flags.name));
  std::printf("token \"%s\" revoked\n", token.name().c_str());
  return absl::OkStatus();
}

}  // namespace

void AddTokenCommands(CLI::App& token, ChosenCommand& chosen) {
  auto create = std::make_shared<CreateFlags>();
  CLI::App* command =
      token.add_subcommand("create", "mint a token; its secret is printed once on stdout");
  command->add_option("--name", create->name, "the actor the audit records")->required();
  command->add_option("--role", create->role, "robot, operator or admin")
      ->required()
      ->check(CLI::IsMember({"robot", "operator", "admin"}));
  command->add_option("--map", create->map, "the one map it may act on; unset: every map");
  command->add_option("--expires-in-s", create->expires_in_s, "lifetime in seconds; 0 = never")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  AddJsonFlag(*command, create->json);
  RunsOnline(*command, chosen, create, &RunCreate);

  auto list = std::make_shared<ListFlags>();
  command = token.add_subcommand("list", "every token (revoked ones too), never a secret");
  AddJsonFlag(*command, list->json);
  RunsOnline(*command, chosen, list, &RunList);

  auto revoke = std::make_shared<RevokeFlags>();
  command = token.add_subcommand("revoke", "revoke a token: its calls are UNAUTHENTICATED");
  command->add_option("NAME", revoke->name, "the token's name")->required();
  RunsOnline(*command, chosen, revoke, &RunRevoke);
}

}  // namespace loopmap
