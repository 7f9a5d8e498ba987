// Access control through the real binaries: loopmapd with auth on (its
// default), the C++ client and the loopmap CLI with tokens, over loopback
// sockets, and the database file checked with a raw SQLite probe so "changes
// nothing" means nothing on disk. Also TLS with a certificate made by the
// openssl command at test time, and the listen policy.
#include <sys/stat.h>

#include <chrono>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "client/map_client.h"
#include "google/protobuf/descriptor.h"
#include "grpcpp/generic/generic_stub.h"
#include "grpcpp/grpcpp.h"
#include "gtest/gtest.h"
#include "httplib.h"
#include "nlohmann/json.hpp"
#include "tests/testing/cli_runner.h"
#include "tests/testing/loopmapd_process.h"
#include "tests/testing/sqlite_probe.h"
#include "tests/testing/temp_dir.h"

namespace loopmap {
namespace {

using ::loopmap::testing::CommandResult;
using ::loopmap::testing::LoopmapdOptions;
using ::loopmap::testing::LoopmapdProcess;
using ::loopmap::testing::QueryInt64;
using ::loopmap::testing::TempDir;

std::string Describe(const CommandResult& r) {
  return absl::StrCat(r.status.ToString(), "\n--- stdout:\n", r.out.substr(0, 3000),
                      "\n--- stderr:\n", r.err.substr(0, 3000));
}

std::string ReadFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// Calls `method` ("/pkg.Service/Method") with one empty message as a generic
// bidirectional call, which works on the wire for every kind of method, and
// returns how it ended. `authorization` empty: no metadata.
grpc::Status CallWithEmptyMessage(const std::shared_ptr<grpc::Channel>& channel,
                                  const std::string& method, const std::string& authorization) {
  grpc::GenericStub stub(channel);
  grpc::ClientContext context;
  if (!authorization.empty()) context.AddMetadata("authorization", authorization);
  // A handler that does not check would answer with data or wait for more:
  // the deadline turns that into a failure instead of a hang.
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(10));
  grpc::CompletionQueue cq;
  std::unique_ptr<grpc::GenericClientAsyncReaderWriter> call =
      stub.PrepareCall(&context, method, &cq);
  void* tag = nullptr;
  bool ok = false;
  call->StartCall(reinterpret_cast<void*>(1));
  cq.Next(&tag, &ok);
  grpc::Slice empty(std::string{});
  grpc::ByteBuffer message(&empty, 1);
  call->Write(message, reinterpret_cast<void*>(2));
  cq.Next(&tag, &ok);
  call->WritesDone(reinterpret_cast<void*>(3));
  cq.Next(&tag, &ok);
  // Whatever the server answers is read before its status can arrive.
  do {
    grpc::ByteBuffer answer;
    call->Read(&answer, reinterpret_cast<void*>(4));
    cq.Next(&tag, &ok);
  } while (ok);
  grpc::Status status;
  call->Finish(&status, reinterpret_cast<void*>(5));
  cq.Next(&tag, &ok);
  cq.Shutdown();
  while (cq.Next(&tag, &ok)) {
  }
  return status;
}

// Every method of loopmap's services, as "/loopmap.v1.Service/Method".
std::vector<std::string> EveryMethod() {
  std::vector<std::string> methods;
  for (const char* name : {"loopmap.v1.MapService", "loopmap.v1.TokenService"}) {
    const google::protobuf::ServiceDescriptor* service =
        google::protobuf::DescriptorPool::generated_pool()->FindServiceByName(name);
    EXPECT_NE(service, nullptr) << name;
    if (service == nullptr) continue;
    for (int i = 0; i < service->method_count(); ++i) {
      methods.push_back(absl::StrCat("/", name, "/", service->method(i)->name()));
    }
  }
  return methods;
}

// Three odometry-only keyframes of `robot` into `map`, 0.5 m apart.
StreamSummary StreamThree(MapClient& client, const std::string& map, const std::string& robot) {
  int sent = 0;
  return client.StreamKeyframes(
      [&](v1::Keyframe* keyframe) {
        if (sent == 3) return false;
        keyframe->Clear();
        keyframe->set_map(map);
        keyframe->set_robot_id(robot);
        keyframe->set_seq(sent);
        keyframe->set_stamp(sent);
        keyframe->mutable_odometry()->set_x(0.5 * sent);
        ++sent;
        return true;
      },
      [](const v1::KeyframeResult&) {});
}

class AuthTest : public ::testing::Test {
 protected:
  AuthTest() : dir_("loopmap-auth") {}

  void SetUp() override {
    LoopmapdOptions options;
    options.db = db();
    options.auth = true;
    absl::StatusOr<std::unique_ptr<LoopmapdProcess>> server = LoopmapdProcess::Start(options);
    ASSERT_TRUE(server.ok()) << server.status();
    server_ = *std::move(server);
    admin_ = server_->AdminToken();
    ASSERT_FALSE(admin_.empty()) << "no " << db() << ".admin-token";
  }

  std::filesystem::path db() const { return dir_ / "loopmap.db"; }

  std::unique_ptr<MapClient> Client(const std::string& token) const {
    return MapClient::Connect(server_->address(), {.token = token, .tls_ca = ""});
  }

  // A new token's secret, made by the admin.
  std::string Mint(const std::string& name, const std::string& role, const std::string& map = "",
                   int64_t expires_in_s = 0) {
    v1::CreateTokenRequest request;
    request.set_name(name);
    request.set_role(role);
    request.set_map(map);
    request.set_expires_in_s(expires_in_s);
    absl::StatusOr<v1::CreateTokenResponse> created = Client(admin_)->CreateToken(request);
    EXPECT_TRUE(created.ok()) << created.status();
    return created.ok() ? created->secret() : "";
  }

  // `loopmap --server ADDR --token TOKEN args...`.
  CommandResult Cli(const std::string& token, std::vector<std::string> args) {
    args.insert(args.begin(), {"--token", token});
    absl::StatusOr<CommandResult> r =
        testing::RunLoopmap(server_->address(), args, dir_.path(), std::chrono::minutes(5));
    EXPECT_TRUE(r.ok()) << r.status();
    return r.ok() ? *r : CommandResult{};
  }

  int64_t Count(const std::string& sql) {
    absl::StatusOr<int64_t> n = QueryInt64(db(), sql);
    EXPECT_TRUE(n.ok()) << n.status();
    return n.ok() ? *n : -1;
  }

  TempDir dir_;
  std::unique_ptr<LoopmapdProcess> server_;
  std::string admin_;
};

TEST_F(AuthTest, EveryMethodRefusesACallWithoutAValidToken) {
  const std::vector<std::string> methods = EveryMethod();
  ASSERT_EQ(methods.size(), 15u) << "a method was added: it must be here and checked";
  std::shared_ptr<grpc::Channel> channel = server_->NewChannel();
  for (const std::string& method : methods) {
    for (const std::string& authorization :
         {std::string(), std::string("Basic YWRtaW46YWRtaW4="), std::string("Bearer "),
          std::string("Bearer lm_not_a_token")}) {
      const grpc::Status status = CallWithEmptyMessage(channel, method, authorization);
      EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAUTHENTICATED)
          << method << " with '" << authorization << "': " << status.error_code() << " "
          << status.error_message();
    }
  }
  // The admin's token gets past the check on every method (whatever the
  // empty request then earns).
  for (const std::string& method : methods) {
    const grpc::Status status = CallWithEmptyMessage(channel, method, "Bearer " + admin_);
    EXPECT_NE(status.error_code(), grpc::StatusCode::DEADLINE_EXCEEDED) << method;
    EXPECT_NE(status.error_code(), grpc::StatusCode::UNAUTHENTICATED) << method;
    EXPECT_NE(status.error_code(), grpc::StatusCode::PERMISSION_DENIED) << method;
  }
  // Load balancers probe health without a token.
  EXPECT_TRUE(testing::WaitUntilServing(channel, std::chrono::seconds(5)).ok());
  // The CLI says what is missing.
  const CommandResult listed = Cli("", {"map", "list"});
  EXPECT_EQ(listed.status.code, 1) << Describe(listed);
  EXPECT_NE(listed.err.find("authorization"), std::string::npos) << listed.err;
}

TEST_F(AuthTest, TheFirstAdminTokenIsWrittenOnceForTheOwnerOnly) {
  struct stat info;
  ASSERT_EQ(::stat((db().string() + ".admin-token").c_str(), &info), 0);
  EXPECT_EQ(info.st_mode & 0777, 0600);
  EXPECT_EQ(admin_.rfind("lm_", 0), 0u);
  EXPECT_EQ(admin_.size(), 3u + 64u);
  // Only its SHA-256 is in the database, and nothing else of it is on disk.
  EXPECT_EQ(Count("SELECT COUNT(*) FROM tokens WHERE name = 'admin' AND role = 'admin' AND "
                  "map_name IS NULL"),
            1);
  for (const char* suffix : {"", "-wal"}) {
    EXPECT_EQ(ReadFile(db().string() + suffix).find(admin_), std::string::npos) << suffix;
  }
  // A restart finds a token and leaves the file alone.
  ASSERT_TRUE(server_->Terminate(std::chrono::seconds(30)).ok());
  ASSERT_TRUE(server_->Restart().ok());
  EXPECT_EQ(server_->AdminToken(), admin_);
  EXPECT_EQ(Count("SELECT COUNT(*) FROM tokens"), 1);
  absl::StatusOr<std::vector<v1::MapInfo>> maps = Client(admin_)->ListMaps();
  EXPECT_TRUE(maps.ok()) << maps.status();
}

TEST_F(AuthTest, ARobotStreamsAndReadsItsOwnMapAndNothingElse) {
  ASSERT_TRUE(Client(admin_)->CreateMap("a").ok());
  ASSERT_TRUE(Client(admin_)->CreateMap("b").ok());
  const std::string robot = Mint("robot-7", "robot", "a");
  std::unique_ptr<MapClient> client = Client(robot);

  absl::StatusOr<std::vector<v1::MapInfo>> maps = client->ListMaps();
  ASSERT_TRUE(maps.ok()) << maps.status();
  ASSERT_EQ(maps->size(), 1u);
  EXPECT_EQ((*maps)[0].name(), "a");
  EXPECT_TRUE(client->GetGraph("a").ok());
  absl::StatusOr<FullGraph> other = client->GetGraph("b");
  EXPECT_EQ(other.status().code(), absl::StatusCode::kPermissionDenied) << other.status();
  EXPECT_NE(other.status().message().find("scoped to map \"a\""), std::string::npos)
      << other.status();
  EXPECT_EQ(client->ListClosures("b").status().code(), absl::StatusCode::kPermissionDenied);

  // Streams: to its map acked, to another map refused with nothing stored.
  auto stream_to = [&](const std::string& map) { return StreamThree(*client, map, "r7"); };
  StreamSummary own = stream_to("a");
  EXPECT_TRUE(own.status.ok()) << own.status;
  EXPECT_EQ(own.acked, 3);
  StreamSummary foreign = stream_to("b");
  EXPECT_EQ(foreign.status.code(), absl::StatusCode::kPermissionDenied) << foreign.status;
  EXPECT_EQ(foreign.acked, 0);
  EXPECT_EQ(Count("SELECT COUNT(*) FROM nodes JOIN maps USING (map_id) WHERE name = 'b'"), 0);
  EXPECT_EQ(Count("SELECT COUNT(*) FROM nodes JOIN maps USING (map_id) WHERE name = 'a'"), 3);

  // No map creation, no tokens.
  const int64_t tokens_before = Count("SELECT COUNT(*) FROM tokens");
  EXPECT_EQ(client->CreateMap("c").status().code(), absl::StatusCode::kPermissionDenied);
  v1::CreateTokenRequest mint;
  mint.set_name("escalated");
  mint.set_role("admin");
  EXPECT_EQ(client->CreateToken(mint).status().code(), absl::StatusCode::kPermissionDenied);
  EXPECT_EQ(client->ListTokens().status().code(), absl::StatusCode::kPermissionDenied);
  EXPECT_EQ(client->RevokeToken("admin").status().code(), absl::StatusCode::kPermissionDenied);
  EXPECT_EQ(Count("SELECT COUNT(*) FROM maps"), 2);
  EXPECT_EQ(Count("SELECT COUNT(*) FROM tokens"), tokens_before);
  EXPECT_EQ(Count("SELECT COUNT(*) FROM tokens WHERE revoked_micros IS NOT NULL"), 0);
}

TEST_F(AuthTest, OnlyAnOperatorRollsBackAndTheAuditNamesItsToken) {
  // make demo's run: a simulated loop with image closures.
  const std::string log = (dir_ / "log").string();
  absl::StatusOr<CommandResult> simulated = testing::RunLoopmap(
      "", {"simulate", "--out", log, "--world", "loop", "--seed", "1"}, dir_.path());
  ASSERT_TRUE(simulated.ok() && simulated->status.success());
  ASSERT_TRUE(Client(admin_)->CreateMap("lab").ok());
  const std::string robot = Mint("robot-1", "robot", "lab");
  const std::string ana = Mint("ana", "operator");
  const CommandResult replay = Cli(robot, {"replay", "--map", "lab", "--quiet", log});
  ASSERT_TRUE(replay.status.success()) << Describe(replay);
  absl::StatusOr<std::vector<v1::Closure>> closures = Client(robot)->ListClosures("lab");
  ASSERT_TRUE(closures.ok()) << closures.status();
  int64_t accepted = 0;
  for (const v1::Closure& closure : *closures) {
    if (closure.state() == v1::CLOSURE_STATE_ACCEPTED) accepted = closure.id();
  }
  ASSERT_GT(accepted, 0) << "the run closed no loop";
  const std::string id = std::to_string(accepted);
  const std::string transitions = "SELECT COUNT(*) FROM closure_transitions";
  const int64_t before = Count(transitions);
  const int64_t head_before = Count("SELECT MAX(version) FROM map_versions");

  // The robot may neither roll back nor see what a rollback would do.
  for (bool dry_run : {true, false}) {
    v1::RollbackRequest request;
    request.set_map("lab");
    request.set_closure_id(accepted);
    request.set_dry_run(dry_run);
    absl::StatusOr<v1::RollbackResponse> denied = Client(robot)->Rollback(request);
    EXPECT_EQ(denied.status().code(), absl::StatusCode::kPermissionDenied) << denied.status();
    EXPECT_NE(denied.status().message().find("needs role operator"), std::string::npos)
        << denied.status();
  }
  // Nor approve one (the check comes before the closure's state is read).
  v1::ApproveClosureRequest approve;
  approve.set_map("lab");
  approve.set_closure_id(accepted);
  EXPECT_EQ(Client(robot)->ApproveClosure(approve).status().code(),
            absl::StatusCode::kPermissionDenied);
  const CommandResult cli_denied = Cli(robot, {"rollback", "--map", "lab", "--closure", id});
  EXPECT_EQ(cli_denied.status.code, 1) << Describe(cli_denied);
  // An operator may not sign as someone else.
  const CommandResult impostor =
      Cli(ana, {"rollback", "--map", "lab", "--closure", id, "--operator", "bob"});
  EXPECT_FALSE(impostor.status.success()) << Describe(impostor);
  EXPECT_NE(impostor.err.find("operator_id \"bob\""), std::string::npos) << impostor.err;
  EXPECT_EQ(Count(transitions), before);
  EXPECT_EQ(Count("SELECT MAX(version) FROM map_versions"), head_before);

  // The operator's dry run, then the rollback, recorded in the token's name.
  const CommandResult dry = Cli(ana, {"rollback", "--map", "lab", "--closure", id, "--dry-run"});
  ASSERT_TRUE(dry.status.success()) << Describe(dry);
  EXPECT_EQ(Count(transitions), before);
  const CommandResult rolled =
      Cli(ana, {"rollback", "--map", "lab", "--closure", id, "--reason", "looks wrong"});
  ASSERT_TRUE(rolled.status.success()) << Describe(rolled);
  EXPECT_GT(Count(transitions), before);
  EXPECT_EQ(Count(absl::StrCat("SELECT COUNT(*) FROM closure_transitions WHERE closure_id = ", id,
                               " AND to_state = 'revoked' AND actor = 'operator:ana'")),
            1);
  EXPECT_EQ(Count("SELECT COUNT(*) FROM restorations WHERE actor = 'operator:ana'"), 1);
}

TEST_F(AuthTest, OnlyAnAdminDeletesAMapAndItsScopedTokensGoWithIt) {
  std::unique_ptr<MapClient> admin = Client(admin_);
  ASSERT_TRUE(admin->CreateMap("old").ok());
  ASSERT_TRUE(admin->CreateMap("kept").ok());
  const std::string robot = Mint("robot-old", "robot", "old");
  const std::string ana = Mint("ana", "operator");
  const std::string kept_robot = Mint("robot-kept", "robot", "kept");
  for (const std::string& map : {std::string("old"), std::string("kept")}) {
    StreamSummary streamed = StreamThree(*Client(map == "old" ? robot : kept_robot), map, "r1");
    ASSERT_EQ(streamed.acked, 3) << streamed.status;
  }
  const std::string old_nodes =
      "SELECT COUNT(*) FROM nodes JOIN maps USING (map_id) WHERE name = 'old'";
  // Neither its robot nor an operator may delete it; the CLI asks for --yes.
  EXPECT_EQ(Client(robot)->DeleteMap("old").status().code(), absl::StatusCode::kPermissionDenied);
  absl::StatusOr<v1::DeleteMapResponse> by_operator = Client(ana)->DeleteMap("old");
  EXPECT_EQ(by_operator.status().code(), absl::StatusCode::kPermissionDenied);
  EXPECT_NE(by_operator.status().message().find("needs role admin"), std::string::npos)
      << by_operator.status();
  const CommandResult unconfirmed = Cli(admin_, {"map", "delete", "old"});
  EXPECT_FALSE(unconfirmed.status.success());
  EXPECT_NE(unconfirmed.err.find("--yes"), std::string::npos) << unconfirmed.err;
  EXPECT_EQ(Count(old_nodes), 3);
  EXPECT_EQ(Count("SELECT COUNT(*) FROM tokens WHERE revoked_micros IS NOT NULL"), 0);

  const CommandResult deleted = Cli(admin_, {"map", "delete", "old", "--yes", "--json"});
  ASSERT_TRUE(deleted.status.success()) << Describe(deleted);
  const nlohmann::json report = nlohmann::json::parse(deleted.out);
  EXPECT_EQ(report["name"], "old");
  EXPECT_EQ(report["node_count"], 3);
  EXPECT_EQ(report["revoked_tokens"], nlohmann::json::array({"robot-old"}));
  EXPECT_EQ(Count("SELECT COUNT(*) FROM maps WHERE name = 'old'"), 0);
  EXPECT_EQ(Count("SELECT COUNT(*) FROM nodes WHERE map_id NOT IN (SELECT map_id FROM maps)"), 0);
  EXPECT_EQ(Count("SELECT COUNT(*) FROM nodes JOIN maps USING (map_id) WHERE name = 'kept'"), 3);
  // Its robot's token is gone with it; the other map's still works.
  EXPECT_EQ(Client(robot)->ListMaps().status().code(), absl::StatusCode::kUnauthenticated);
  EXPECT_TRUE(Client(kept_robot)->ListClosures("kept").ok());
  EXPECT_EQ(admin->DeleteMap("old").status().code(), absl::StatusCode::kNotFound);
  // A map made again under the name starts empty.
  ASSERT_TRUE(admin->CreateMap("old").ok());
  absl::StatusOr<std::vector<v1::MapInfo>> maps = admin->ListMaps();
  ASSERT_TRUE(maps.ok());
  for (const v1::MapInfo& map : *maps) {
    if (map.name() == "old") {
      EXPECT_EQ(map.node_count(), 0);
    }
  }
}

TEST_F(AuthTest, RevokedAndExpiredTokensAreRefusedAndTheCliManagesTokens) {
  // The CLI's token commands, as an admin with the token file.
  absl::StatusOr<CommandResult> created =
      testing::RunLoopmap(server_->address(),
                          {"--token-file", db().string() + ".admin-token", "token", "create",
                           "--name", "ops-1", "--role", "operator"},
                          dir_.path());
  ASSERT_TRUE(created.ok() && created->status.success()) << Describe(*created);
  const std::string ops = created->out.substr(0, created->out.find('\n'));
  EXPECT_EQ(ops.rfind("lm_", 0), 0u) << created->out;
  EXPECT_TRUE(Client(ops)->ListMaps().ok());

  const std::string brief = Mint("brief", "robot", "", /*expires_in_s=*/1);
  EXPECT_TRUE(Client(brief)->ListMaps().ok());

  const CommandResult revoked = Cli(admin_, {"token", "revoke", "ops-1"});
  ASSERT_TRUE(revoked.status.success()) << Describe(revoked);
  absl::StatusOr<std::vector<v1::MapInfo>> after = Client(ops)->ListMaps();
  EXPECT_EQ(after.status().code(), absl::StatusCode::kUnauthenticated) << after.status();
  EXPECT_NE(after.status().message().find("\"ops-1\" is revoked"), std::string::npos);
  // Revoking twice, an unknown name, a duplicate name, a bad role: refused by
  // name, nothing changes.
  EXPECT_EQ(Cli(admin_, {"token", "revoke", "ops-1"}).status.code, 1);
  const CommandResult unknown = Cli(admin_, {"token", "revoke", "nobody"});
  EXPECT_NE(unknown.err.find("no token named \"nobody\""), std::string::npos) << unknown.err;
  const CommandResult duplicate =
      Cli(admin_, {"token", "create", "--name", "ops-1", "--role", "robot"});
  EXPECT_NE(duplicate.err.find("token.name"), std::string::npos) << Describe(duplicate);
  v1::CreateTokenRequest bad;
  bad.set_name("x");
  bad.set_role("superuser");
  absl::StatusOr<v1::CreateTokenResponse> refused = Client(admin_)->CreateToken(bad);
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(refused.status().message().find("role"), std::string::npos) << refused.status();
  EXPECT_EQ(Count("SELECT COUNT(*) FROM tokens"), 3);

  const CommandResult listed = Cli(admin_, {"token", "list", "--json"});
  ASSERT_TRUE(listed.status.success()) << Describe(listed);
  const nlohmann::json tokens = nlohmann::json::parse(listed.out);
  ASSERT_EQ(tokens.size(), 3u);
  for (const nlohmann::json& token : tokens) {
    EXPECT_FALSE(token.contains("secret"));
    EXPECT_EQ(token["revoked_micros"].get<int64_t>() != 0, token["name"] == "ops-1") << token;
  }
  EXPECT_EQ(listed.out.find("lm_"), std::string::npos);

  std::this_thread::sleep_for(std::chrono::milliseconds(1200));
  absl::StatusOr<std::vector<v1::MapInfo>> expired = Client(brief)->ListMaps();
  EXPECT_EQ(expired.status().code(), absl::StatusCode::kUnauthenticated) << expired.status();
  EXPECT_NE(expired.status().message().find("expired"), std::string::npos);
}

class TlsTest : public ::testing::Test {
 protected:
  TlsTest() : dir_("loopmap-tls") {}
  TempDir dir_;
};

TEST_F(TlsTest, TheCliTalksToATlsServerWithTheCaAndPlaintextFailsCleanly) {
  const std::string key = (dir_ / "server.key").string();
  const std::string cert = (dir_ / "server.pem").string();
  absl::StatusOr<CommandResult> made =
      testing::RunCommand({"/usr/bin/openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes",
                           "-keyout", key, "-out", cert, "-days", "1", "-subj", "/CN=localhost",
                           "-addext", "subjectAltName=IP:127.0.0.1,DNS:localhost"},
                          dir_.path(), std::chrono::seconds(60));
  ASSERT_TRUE(made.ok() && made->status.success()) << (made.ok() ? Describe(*made) : "");

  LoopmapdOptions options;
  options.db = dir_ / "loopmap.db";
  options.auth = true;
  options.extra_flags = {"--tls-cert", cert, "--tls-key", key, "--http", "127.0.0.1:0"};
  options.tls_ca = cert;
  absl::StatusOr<std::unique_ptr<LoopmapdProcess>> server = LoopmapdProcess::Start(options);
  ASSERT_TRUE(server.ok()) << server.status();
  const std::string token_file = options.db.string() + ".admin-token";

  absl::StatusOr<CommandResult> created = testing::RunLoopmap(
      (*server)->address(),
      {"--tls-ca", cert, "--token-file", token_file, "map", "create", "secure"}, dir_.path());
  ASSERT_TRUE(created.ok() && created->status.success()) << Describe(*created);
  absl::StatusOr<CommandResult> listed = testing::RunLoopmap(
      (*server)->address(), {"--tls-ca", cert, "--token-file", token_file, "map", "list"},
      dir_.path());
  ASSERT_TRUE(listed.ok() && listed->status.success()) << Describe(*listed);
  EXPECT_NE(listed->out.find("secure"), std::string::npos);

  absl::StatusOr<CommandResult> plain =
      testing::RunLoopmap((*server)->address(), {"--token-file", token_file, "map", "list"},
                          dir_.path(), std::chrono::seconds(60));
  ASSERT_TRUE(plain.ok());
  EXPECT_EQ(plain->status.code, 1) << Describe(*plain);
  EXPECT_NE(plain->err.find("loopmap: server"), std::string::npos) << plain->err;
  EXPECT_EQ(plain->out, "");

  // The HTTP surface is HTTPS with the same certificate; plain HTTP gets nothing.
  httplib::SSLClient https("127.0.0.1", (*server)->http_port());
  https.set_ca_cert_path(cert.c_str());
  https.enable_server_certificate_verification(true);
  httplib::Result maps =
      https.Get("/api/v1/maps", {{"Authorization", "Bearer " + (*server)->AdminToken()}});
  ASSERT_TRUE(maps) << httplib::to_string(maps.error());
  EXPECT_EQ(maps->status, 200);
  EXPECT_NE(maps->body.find("secure"), std::string::npos);
  // The page's login cookie is Secure over HTTPS.
  httplib::Result login =
      https.Post("/login", "token=" + (*server)->AdminToken(), "application/x-www-form-urlencoded");
  ASSERT_TRUE(login);
  EXPECT_NE(login->get_header_value("Set-Cookie").find("; Secure"), std::string::npos);
  httplib::Client http("127.0.0.1", (*server)->http_port());
  httplib::Result cleartext = http.Get("/healthz");
  EXPECT_FALSE(cleartext && cleartext->status == 200);
}

TEST(ListenPolicyTest, LoopmapdRefusesANetworkAddressWithoutTlsOrWithoutAuth) {
  TempDir dir("loopmap-listen");
  const std::string binary = testing::BinaryPath("loopmapd").string();
  const std::string db = (dir / "loopmap.db").string();
  absl::StatusOr<CommandResult> plaintext = testing::RunCommand(
      {binary, "--db", db, "--listen", "0.0.0.0:0"}, dir.path(), std::chrono::seconds(30));
  ASSERT_TRUE(plaintext.ok());
  EXPECT_EQ(plaintext->status.code, 1) << Describe(*plaintext);
  EXPECT_NE(plaintext->err.find("--tls-cert"), std::string::npos) << plaintext->err;
  absl::StatusOr<CommandResult> no_auth =
      testing::RunCommand({binary, "--db", db, "--listen", "0.0.0.0:0", "--no-auth"}, dir.path(),
                          std::chrono::seconds(30));
  ASSERT_TRUE(no_auth.ok());
  EXPECT_EQ(no_auth->status.code, 1) << Describe(*no_auth);
  EXPECT_NE(no_auth->err.find("--no-auth"), std::string::npos) << no_auth->err;
  // Refused before the database was touched.
  EXPECT_FALSE(std::filesystem::exists(db));
}

}  // namespace
}  // namespace loopmap
