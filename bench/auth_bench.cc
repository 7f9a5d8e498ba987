// What access control costs: the check itself (CallAuthorizer::Authenticate:
// SHA-256 of the secret, one indexed SQLite lookup) against auth off, on a
// token table of --tokens rows, and a unary call (ListMaps) end to end
// through a real gRPC server in this process with auth on against the same
// server with auth off, in the same run. Prints JSON.
//
//   auth_bench [--calls N] [--tokens N]
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "CLI/CLI.hpp"
#include "absl/strings/str_cat.h"
#include "bench/ingest_server.h"
#include "bench/percentile.h"
#include "client/map_client.h"
#include "nlohmann/json.hpp"
#include "server/auth/call_authorizer.h"
#include "server/auth/token_secret.h"
#include "storage/sqlite/sqlite_token_store.h"
#include "tools/flags.h"

namespace loopmap {
namespace {

// Microseconds of each of `calls` runs of `fn`.
template <typename Fn>
std::vector<double> TimeEach(int calls, Fn fn) {
  std::vector<double> us;
  us.reserve(calls);
  for (int i = 0; i < calls; ++i) {
    const auto start = std::chrono::steady_clock::now();
    fn();
    us.push_back(MsSince(start) * 1000);
  }
  return us;
}

int Run(int calls, int token_count) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / absl::StrCat("loopmap-auth-bench-", ::getpid());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  SystemClock clock;
  nlohmann::ordered_json out = {{"bench", "auth"}, {"calls", calls}, {"tokens", token_count}};

  // The check alone.
  absl::StatusOr<std::unique_ptr<SqliteTokenStore>> tokens =
      SqliteTokenStore::Open((dir / "tokens.db").string());
  if (!tokens.ok()) {
    std::fprintf(stderr, "auth_bench: %s\n", tokens.status().ToString().c_str());
    return 1;
  }
  std::string secret;
  for (int i = 0; i < token_count; ++i) {
    secret = *NewTokenSecret();
    TokenRecord token;
    token.name = absl::StrCat("robot-", i);
    token.role = "robot";
    token.map_name = "lab";
    if (!(*tokens)->AddToken(token, Sha256Hex(secret)).ok()) return 1;
  }
  const CallAuthorizer on(tokens->get(), &clock);
  const CallAuthorizer off(nullptr, &clock);
  const std::string header = "Bearer " + secret;
  const std::vector<double> check_on =
      TimeEach(calls, [&] { (void)on.Authenticate(absl::string_view(header)); });
  const std::vector<double> check_off =
      TimeEach(calls, [&] { (void)off.Authenticate(absl::string_view(header)); });
  out["authenticate_us"] = PercentilesJson(check_on);
  out["authenticate_off_us"] = PercentilesJson(check_off);

  // A unary call end to end, each server on its own database.
  for (bool auth : {false, true}) {
    bench::ServerConfig config;
    config.db_path = (dir / (auth ? "on.db" : "off.db")).string();
    config.auth = auth;
    absl::StatusOr<std::unique_ptr<bench::InProcessServer>> server =
        bench::InProcessServer::Start(config);
    if (!server.ok()) {
      std::fprintf(stderr, "auth_bench: %s\n", server.status().ToString().c_str());
      return 1;
    }
    std::unique_ptr<MapClient> client = MapClient::Connect(
        absl::StrCat("127.0.0.1:", (*server)->port()), {.token = (*server)->token(), .tls_ca = ""});
    if (!client->CreateMap("lab").ok()) return 1;
    (void)TimeEach(100, [&] { (void)client->ListMaps(); });  // Warm the channel.
    const std::vector<double> us = TimeEach(calls / 10, [&] {
      if (!client->ListMaps().ok()) std::abort();
    });
    out[auth ? "list_maps_auth_us" : "list_maps_no_auth_us"] = PercentilesJson(us);
  }
  const double p50_on = out["list_maps_auth_us"]["p50"].get<double>();
  const double p50_off = out["list_maps_no_auth_us"]["p50"].get<double>();
  out["list_maps_p50_ratio_vs_no_auth"] = JsonNumber(p50_on / p50_off);
  std::printf("%s\n", out.dump(2).c_str());
  std::filesystem::remove_all(dir);
  return 0;
}

}  // namespace
}  // namespace loopmap

int main(int argc, char** argv) {
  CLI::App app("what token checks cost, against auth off in the same run", "auth_bench");
  int calls = 20000;
  int tokens = 1000;
  app.add_option("--calls", calls, "checks timed (a tenth as many gRPC calls)")
      ->check(loopmap::AtLeast(10))
      ->capture_default_str();
  app.add_option("--tokens", tokens, "tokens in the table looked up")
      ->check(loopmap::AtLeast(1))
      ->capture_default_str();
  if (std::optional<int> exit_code = loopmap::ParseBenchFlags(app, argc, argv)) {
    return *exit_code;
  }
  return loopmap::Run(calls, tokens);
}
