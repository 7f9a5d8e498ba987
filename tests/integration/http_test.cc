// loopmapd's HTTP surface (--http) through a real loopmapd and a real HTTP
// client (cpp-httplib's) on loopback: the JSON reads agree with gRPC, the
// rollback action and its dry run obey the roles, bad input on every endpoint
// is a 4xx that changes nothing (checked in the SQLite file), and /metrics
// parses as Prometheus text and counts what it claims.
#include <map>
#include <memory>
#include <regex>
#include <string>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "client/map_client.h"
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
using ::loopmap::testing::TempDir;
using nlohmann::json;

// One loopmapd with --http for the whole suite, holding make demo's run
// streamed by a robot token scoped to "lab", and an empty map "other".
class HttpTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir("loopmap-http");
    LoopmapdOptions options;
    options.db = db();
    options.auth = true;
    // Robot proposals scored below 0.5 are pending (the approval test's).
    options.extra_flags = {"--http", "127.0.0.1:0", "--proposed-uncertain-below-score", "0.5"};
    absl::StatusOr<std::unique_ptr<LoopmapdProcess>> server = LoopmapdProcess::Start(options);
    ASSERT_TRUE(server.ok()) << server.status();
    server_ = server->release();
    admin_ = new std::string(server_->AdminToken());
    std::unique_ptr<MapClient> admin = Grpc(*admin_);
    ASSERT_TRUE(admin->CreateMap("lab").ok());
    ASSERT_TRUE(admin->CreateMap("other").ok());
    robot_ = new std::string(Mint("robot-1", "robot", "lab"));
    operator_ = new std::string(Mint("ana", "operator", ""));
    const std::string log = (*dir_ / "log").string();
    absl::StatusOr<CommandResult> simulated = testing::RunLoopmap(
        "", {"simulate", "--out", log, "--world", "loop", "--seed", "1"}, dir_->path());
    ASSERT_TRUE(simulated.ok() && simulated->status.success());
    absl::StatusOr<CommandResult> replay = testing::RunLoopmap(
        server_->address(), {"--token", *robot_, "replay", "--map", "lab", "--quiet", log},
        dir_->path());
    ASSERT_TRUE(replay.ok() && replay->status.success());
  }
  static void TearDownTestSuite() {
    delete server_;
    delete admin_;
    delete robot_;
    delete operator_;
    delete dir_;
  }

  static std::filesystem::path db() { return *dir_ / "loopmap.db"; }
  static std::unique_ptr<MapClient> Grpc(const std::string& token) {
    return MapClient::Connect(server_->address(), {.token = token, .tls_ca = ""});
  }
  static std::string Mint(const std::string& name, const std::string& role,
                          const std::string& map) {
    v1::CreateTokenRequest request;
    request.set_name(name);
    request.set_role(role);
    request.set_map(map);
    absl::StatusOr<v1::CreateTokenResponse> created = Grpc(*admin_)->CreateToken(request);
    EXPECT_TRUE(created.ok()) << created.status();
    return created.ok() ? created->secret() : "";
  }

  static httplib::Result Get(const std::string& path, const std::string& token) {
    httplib::Client client("127.0.0.1", server_->http_port());
    httplib::Headers headers;
    if (!token.empty()) headers.emplace("Authorization", "Bearer " + token);
    return client.Get(path.c_str(), headers);
  }
  static httplib::Result Post(const std::string& path, const std::string& token,
                              const std::string& body) {
    httplib::Client client("127.0.0.1", server_->http_port());
    httplib::Headers headers;
    if (!token.empty()) headers.emplace("Authorization", "Bearer " + token);
    return client.Post(path.c_str(), headers, body, "application/json");
  }
  static int64_t Count(const std::string& sql) {
    absl::StatusOr<int64_t> n = testing::QueryInt64(db(), sql);
    EXPECT_TRUE(n.ok()) << n.status();
    return n.ok() ? *n : -1;
  }
  // What a change would touch: closure states, transitions, versions.
  static std::string Fingerprint() {
    return absl::StrCat(Count("SELECT COUNT(*) FROM closure_transitions"), "/",
                        Count("SELECT COUNT(*) FROM map_versions"), "/",
                        Count("SELECT COUNT(*) FROM restorations"), "/",
                        Count("SELECT COUNT(*) FROM closures WHERE state = 'revoked'"), "/",
                        Count("SELECT COUNT(*) FROM approvals"));
  }

  static TempDir* dir_;
  static LoopmapdProcess* server_;
  static std::string* admin_;
  static std::string* robot_;
  static std::string* operator_;
};

TempDir* HttpTest::dir_ = nullptr;
LoopmapdProcess* HttpTest::server_ = nullptr;
std::string* HttpTest::admin_ = nullptr;
std::string* HttpTest::robot_ = nullptr;
std::string* HttpTest::operator_ = nullptr;

TEST_F(HttpTest, TheJsonReadsAgreeWithGrpc) {
  absl::StatusOr<std::vector<v1::Closure>> closures = Grpc(*robot_)->ListClosures("lab");
  ASSERT_TRUE(closures.ok()) << closures.status();
  ASSERT_FALSE(closures->empty());
  absl::StatusOr<FullGraph> graph = Grpc(*robot_)->GetGraph("lab");
  ASSERT_TRUE(graph.ok());

  httplib::Result maps = Get("/api/v1/maps", *robot_);
  ASSERT_TRUE(maps);
  ASSERT_EQ(maps->status, 200) << maps->body;
  const json listed = json::parse(maps->body);
  ASSERT_EQ(listed["maps"].size(), 1u) << "a robot scoped to lab sees lab only";
  EXPECT_EQ(listed["maps"][0]["name"], "lab");

  httplib::Result all = Get("/api/v1/maps/lab/closures", *robot_);
  ASSERT_EQ(all->status, 200) << all->body;
  EXPECT_EQ(json::parse(all->body)["closures"].size(), closures->size());
  int64_t accepted = 0;
  for (const v1::Closure& closure : *closures) {
    accepted += closure.state() == v1::CLOSURE_STATE_ACCEPTED;
  }
  httplib::Result filtered = Get("/api/v1/maps/lab/closures?state=accepted", *robot_);
  const json only = json::parse(filtered->body)["closures"];
  EXPECT_EQ(static_cast<int64_t>(only.size()), accepted);
  for (const json& closure : only) EXPECT_EQ(closure["state"], "CLOSURE_STATE_ACCEPTED");
  httplib::Result high = Get("/api/v1/maps/lab/closures?min_score=1e9", *robot_);
  EXPECT_EQ(json::parse(high->body)["closures"].size(), 0u);
  // Each closure names its robots (the simulated robot's, on both ends); the
  // robot filter keeps that robot's closures and no other's.
  ASSERT_FALSE(closures->empty());
  const std::string robot = (*closures)[0].query_robot();
  EXPECT_FALSE(robot.empty());
  for (const v1::Closure& closure : *closures) {
    EXPECT_EQ(closure.query_robot(), robot);
    EXPECT_EQ(closure.matched_robot(), robot);
  }
  httplib::Result by_robot = Get("/api/v1/maps/lab/closures?robot=" + robot, *robot_);
  EXPECT_EQ(json::parse(by_robot->body)["closures"].size(), closures->size());
  httplib::Result nobody = Get("/api/v1/maps/lab/closures?robot=nobody", *robot_);
  EXPECT_EQ(json::parse(nobody->body)["closures"].size(), 0u);

  const std::string id = std::to_string((*closures)[0].id());
  httplib::Result one = Get("/api/v1/maps/lab/closures/" + id, *robot_);
  ASSERT_EQ(one->status, 200) << one->body;
  const json detail = json::parse(one->body);
  EXPECT_EQ(detail["closure"]["id"], id);  // int64 is a string in proto JSON.
  EXPECT_FALSE(detail["audit"].empty());

  httplib::Result nodes = Get("/api/v1/maps/lab/graph", *robot_);
  ASSERT_EQ(nodes->status, 200);
  const json chunk = json::parse(nodes->body);
  EXPECT_EQ(chunk["nodes"].size(), graph->nodes.size());
  EXPECT_EQ(chunk["edges"].size(), graph->edges.size());
  EXPECT_EQ(chunk["version"], std::to_string(graph->version));
  httplib::Result first = Get("/api/v1/maps/lab/graph?version=1", *robot_);
  EXPECT_EQ(json::parse(first->body)["nodes"].size(), 1u);

  httplib::Result versions = Get("/api/v1/maps/lab/versions", *robot_);
  EXPECT_EQ(versions->status, 200);
  httplib::Result diff = Get("/api/v1/maps/lab/diff?from=1", *robot_);
  ASSERT_EQ(diff->status, 200) << diff->body;
  EXPECT_EQ(json::parse(diff->body)["nodes_compared"], "1");
  httplib::Result navigation =
      Get("/api/v1/maps/lab/navigation?robot=" + graph->nodes[0].robot_id(), *robot_);
  EXPECT_EQ(navigation->status, 200) << navigation->body;
  EXPECT_EQ(Get("/healthz", "")->body, "ok\n");
}

TEST_F(HttpTest, BadInputOnEveryEndpointIsA4xxWithAMessageAndChangesNothing) {
  const std::string before = Fingerprint();
  struct Case {
    std::string method, path, body;
    int status;
    std::string says;
  };
  const std::vector<Case> cases = {
      {"GET", "/api/v1/maps/nope/closures", "", 403, "scoped to map \"lab\""},
      {"GET", "/api/v1/maps/lab/closures/999999", "", 404, "999999"},
      {"GET", "/api/v1/maps/lab/closures?state=happy", "", 400, "state"},
      {"GET", "/api/v1/maps/lab/closures?min_score=x", "", 400, "min_score"},
      {"GET", "/api/v1/maps/lab/graph?version=-3", "", 400, "version"},
      {"GET", "/api/v1/maps/lab/graph?version=99999", "", 404, "99999"},
      {"GET", "/api/v1/maps/lab/diff", "", 400, "from"},
      {"GET", "/api/v1/maps/lab/diff?from=1&to=abc", "", 400, "to"},
      {"GET", "/api/v1/maps/lab/navigation", "", 400, "robot_id"},
      {"GET", "/api/v1/../../etc/passwd", "", 404, "no such resource"},
      {"GET", "/api/v1/maps/lab/closures/1/../../../../../etc/passwd", "", 404, "no such"},
      {"GET", "/static/..%2f..%2fmap.db", "", 404, "no such resource"},
      {"POST", "/api/v1/maps/lab/closures/1/rollback", "{not json", 400, "JSON"},
      {"POST", "/api/v1/maps/lab/closures/1/rollback", "[1]", 400, "JSON object"},
      {"POST", "/api/v1/maps/lab/closures/1/rollback", R"({"dry_run":"yes"})", 400, "body.dry_run"},
      {"POST", "/api/v1/maps/lab/closures/1/rollback", R"({"force":true})", 400, "body.force"},
      {"POST", "/api/v1/maps/lab/closures/999999/rollback", "{}", 404, "999999"},
      {"POST", "/api/v1/maps/nope/closures/1/rollback", "{}", 404, "nope"},
      {"POST", "/api/v1/maps/lab/closures/1/rollback", std::string(100 << 10, ' '), 413,
       "body over"},
      {"POST", "/api/v1/maps/lab/closures/1/approve", "{not json", 400, "JSON"},
      {"POST", "/api/v1/maps/lab/closures/1/approve", R"({"force":true})", 400, "body.force"},
      {"POST", "/api/v1/maps/lab/closures/999999/approve", "{}", 404, "999999"},
      {"POST", "/api/v1/maps/lab/closures/0/approve", "{}", 400, "closure_id"},
  };
  for (const Case& c : cases) {
    // The operator (unscoped) for POST, the robot (scoped to lab) for GET.
    const std::string& token = c.method == "POST" ? *operator_ : *robot_;
    httplib::Result r = c.method == "POST" ? Post(c.path, token, c.body) : Get(c.path, token);
    ASSERT_TRUE(r) << c.path;
    EXPECT_EQ(r->status, c.status) << c.method << " " << c.path << ": " << r->body;
    const json body = json::parse(r->body, nullptr, false);
    ASSERT_FALSE(body.is_discarded()) << c.path << ": " << r->body;
    EXPECT_NE(body.value("error", "").find(c.says), std::string::npos)
        << c.method << " " << c.path << ": " << r->body;
  }
  EXPECT_EQ(Fingerprint(), before);
}

TEST_F(HttpTest, RollbackObeysTheRolesAndTheDryRunChangesNothing) {
  absl::StatusOr<std::vector<v1::Closure>> closures = Grpc(*admin_)->ListClosures("lab");
  ASSERT_TRUE(closures.ok());
  int64_t target = 0;
  for (const v1::Closure& closure : *closures) {
    if (closure.state() == v1::CLOSURE_STATE_ACCEPTED) target = closure.id();
  }
  ASSERT_GT(target, 0);
  const std::string path = absl::StrCat("/api/v1/maps/lab/closures/", target, "/rollback");
  const std::string before = Fingerprint();
  // No token, and every endpoint says how to authenticate.
  for (const std::string& endpoint : {std::string("/api/v1/maps"), std::string("/metrics"),
                                      std::string("/api/v1/maps/lab/closures")}) {
    httplib::Result anonymous = Get(endpoint, "");
    EXPECT_EQ(anonymous->status, 401) << endpoint;
    EXPECT_EQ(anonymous->get_header_value("WWW-Authenticate"), "Bearer");
  }
  EXPECT_EQ(Post(path, "", R"({"dry_run":true})")->status, 401);
  EXPECT_EQ(Post(path, "lm_forged", R"({"dry_run":true})")->status, 401);
  httplib::Result robot = Post(path, *robot_, R"({"dry_run":true})");
  EXPECT_EQ(robot->status, 403) << robot->body;
  EXPECT_NE(robot->body.find("needs role operator"), std::string::npos) << robot->body;
  EXPECT_EQ(Fingerprint(), before);

  httplib::Result dry = Post(path, *operator_, R"({"dry_run":true})");
  ASSERT_EQ(dry->status, 200) << dry->body;
  const json report = json::parse(dry->body);
  EXPECT_EQ(report["dry_run"], true);
  ASSERT_FALSE(report["revoked_closures"].empty());
  EXPECT_EQ(report["revoked_closures"][0], std::to_string(target));
  EXPECT_EQ(Fingerprint(), before);

  httplib::Result done = Post(path, *operator_, R"({"reason":"from the page"})");
  ASSERT_EQ(done->status, 200) << done->body;
  EXPECT_EQ(json::parse(done->body)["revoked_closures"], report["revoked_closures"]);
  EXPECT_EQ(
      Count(absl::StrCat("SELECT COUNT(*) FROM closure_transitions WHERE closure_id = ", target,
                         " AND actor = 'operator:ana' AND reason LIKE "
                         "'%from the page%'")),
      1);
  // Revoked once: a second rollback is refused and changes nothing more.
  const std::string after = Fingerprint();
  EXPECT_EQ(Post(path, *operator_, "{}")->status / 100, 4);
  EXPECT_EQ(Fingerprint(), after);
}

TEST_F(HttpTest, ApprovalObeysTheRolesAndIsSignedByTheOperator) {
  // A robot whose last keyframe proposes a loop it is unsure of (score 0.1):
  // the closure is pending.
  ASSERT_TRUE(Grpc(*admin_)->CreateMap("approvals").ok());
  int k = 0;
  StreamSummary streamed = Grpc(*admin_)->StreamKeyframes(
      [&](v1::Keyframe* keyframe) {
        if (k == 6) return false;
        keyframe->set_map("approvals");
        keyframe->set_robot_id("r1");
        keyframe->set_seq(k + 1);
        keyframe->set_stamp(k);
        // Out along x and back: keyframe 5 stands where keyframe 1 stood.
        keyframe->mutable_odometry()->set_x(k <= 3 ? k : 6 - k);
        keyframe->mutable_odometry()->set_theta(k <= 3 ? 0.0 : M_PI);
        if (k == 5) {
          v1::ProposedLoop* loop = keyframe->add_proposed_loops();
          loop->set_matched_node(1);
          loop->mutable_relative_pose()->set_theta(M_PI);
          for (double c : {0.01, 0.0, 0.0, 0.0, 0.01, 0.0, 0.0, 0.0, 0.001})
            loop->add_covariance(c);
          loop->set_score(0.1);
        }
        ++k;
        return true;
      },
      [](const v1::KeyframeResult&) {});
  ASSERT_TRUE(streamed.status.ok()) << streamed.status;
  ASSERT_EQ(streamed.acked, 6);
  absl::StatusOr<std::vector<v1::Closure>> closures = Grpc(*admin_)->ListClosures("approvals");
  ASSERT_TRUE(closures.ok());
  ASSERT_EQ(closures->size(), 1u);
  ASSERT_EQ((*closures)[0].state(), v1::CLOSURE_STATE_PENDING);
  const std::string path =
      absl::StrCat("/api/v1/maps/approvals/closures/", (*closures)[0].id(), "/approve");
  const std::string before = Fingerprint();
  EXPECT_EQ(Post(path, "", "{}")->status, 401);
  const std::string lab_robot = Mint("robot-approvals", "robot", "approvals");
  httplib::Result robot = Post(path, lab_robot, "{}");
  EXPECT_EQ(robot->status, 403) << robot->body;
  EXPECT_NE(robot->body.find("needs role operator"), std::string::npos) << robot->body;
  EXPECT_EQ(Fingerprint(), before);

  httplib::Result dry = Post(path, *operator_, R"({"dry_run":true})");
  ASSERT_EQ(dry->status, 200) << dry->body;
  const json report = json::parse(dry->body);
  EXPECT_EQ(report["dry_run"], true);
  EXPECT_EQ(report["released_robot"], "r1");
  EXPECT_EQ(report["actor"], "operator:ana");
  EXPECT_EQ(Fingerprint(), before);

  httplib::Result done = Post(path, *operator_, R"({"reason":"checked on camera"})");
  ASSERT_EQ(done->status, 200) << done->body;
  EXPECT_EQ(json::parse(done->body)["version"], report["version"]);
  EXPECT_EQ(Count(absl::StrCat(
                "SELECT COUNT(*) FROM closure_transitions WHERE closure_id = ", (*closures)[0].id(),
                " AND to_state = 'accepted' AND actor = 'operator:ana' AND reason "
                "LIKE '%checked on camera%'")),
            1);
  EXPECT_EQ(Count("SELECT COUNT(*) FROM approvals WHERE actor = 'operator:ana'"), 1);
  // Accepted now: a second approval is refused and changes nothing.
  const std::string after = Fingerprint();
  httplib::Result again = Post(path, *operator_, "{}");
  EXPECT_EQ(again->status / 100, 4) << again->body;
  EXPECT_NE(again->body.find("only a pending closure"), std::string::npos) << again->body;
  EXPECT_EQ(Fingerprint(), after);
}

TEST_F(HttpTest, OnlyAnAdminDeletesAMap) {
  ASSERT_TRUE(Grpc(*admin_)->CreateMap("scratch").ok());
  auto remove = [](const std::string& token) {
    httplib::Client client("127.0.0.1", server_->http_port());
    return client.Delete("/api/v1/maps/scratch", {{"Authorization", "Bearer " + token}});
  };
  const std::string maps = "SELECT COUNT(*) FROM maps WHERE name = 'scratch'";
  httplib::Result by_operator = remove(*operator_);
  EXPECT_EQ(by_operator->status, 403) << by_operator->body;
  EXPECT_NE(by_operator->body.find("needs role admin"), std::string::npos) << by_operator->body;
  EXPECT_EQ(remove(*robot_)->status, 403);
  // The page's cookie alone cannot delete (another site's request could carry it).
  httplib::Client cookie_client("127.0.0.1", server_->http_port());
  httplib::Result by_cookie =
      cookie_client.Delete("/api/v1/maps/scratch", {{"Cookie", "loopmap_token=" + *admin_}});
  EXPECT_EQ(by_cookie->status, 403) << by_cookie->body;
  EXPECT_EQ(Count(maps), 1);
  httplib::Result done = remove(*admin_);
  ASSERT_EQ(done->status, 200) << done->body;
  EXPECT_EQ(json::parse(done->body)["map"]["name"], "scratch");
  EXPECT_EQ(Count(maps), 0);
  EXPECT_EQ(remove(*admin_)->status, 404);
}

TEST_F(HttpTest, TheLoginFormSetsACookieAndACookieWriteNeedsThePagesHeader) {
  httplib::Client client("127.0.0.1", server_->http_port());
  httplib::Result page = client.Get("/");
  ASSERT_EQ(page->status, 200);
  EXPECT_NE(page->body.find("loopmap audit"), std::string::npos);
  EXPECT_EQ(page->get_header_value("X-Frame-Options"), "DENY");
  httplib::Result bad =
      client.Post("/login", "token=lm_forged", "application/x-www-form-urlencoded");
  EXPECT_EQ(bad->status, 401);
  EXPECT_FALSE(bad->has_header("Set-Cookie"));
  httplib::Result good =
      client.Post("/login", "token=" + *operator_, "application/x-www-form-urlencoded");
  ASSERT_EQ(good->status, 303) << good->body;
  const std::string cookie = good->get_header_value("Set-Cookie");
  EXPECT_NE(cookie.find("HttpOnly"), std::string::npos) << cookie;
  EXPECT_NE(cookie.find("SameSite=Strict"), std::string::npos) << cookie;
  const std::string pair = cookie.substr(0, cookie.find(';'));
  httplib::Result read = client.Get("/api/v1/maps", {{"Cookie", pair}});
  EXPECT_EQ(read->status, 200) << read->body;
  // A write by cookie alone (what another site's form could send) is refused.
  absl::StatusOr<std::vector<v1::Closure>> closures = Grpc(*admin_)->ListClosures("lab");
  ASSERT_TRUE(closures.ok() && !closures->empty());
  const std::string path =
      absl::StrCat("/api/v1/maps/lab/closures/", closures->back().id(), "/rollback");
  const std::string before = Fingerprint();
  httplib::Result forged = client.Post(path, {{"Cookie", pair}}, "{}", "application/json");
  EXPECT_EQ(forged->status, 403) << forged->body;
  EXPECT_NE(forged->body.find("X-Loopmap-Request"), std::string::npos);
  EXPECT_EQ(Fingerprint(), before);
  httplib::Result dry = client.Post(path, {{"Cookie", pair}, {"X-Loopmap-Request", "1"}},
                                    R"({"dry_run":true})", "application/json");
  EXPECT_NE(dry->status, 403) << dry->body;
  EXPECT_EQ(Fingerprint(), before);
}

TEST_F(HttpTest, MetricsParseAsPrometheusTextAndCountWhatTheyClaim) {
  // One answered request before the scrape (a request is counted once answered).
  ASSERT_EQ(Get("/healthz", "")->status, 200);
  // One keyframe refused by map "other" (a negative seq).
  bool sent = false;
  StreamSummary refused = Grpc(*admin_)->StreamKeyframes(
      [&](v1::Keyframe* keyframe) {
        if (sent) return false;
        keyframe->Clear();
        keyframe->set_map("other");
        keyframe->set_robot_id("r");
        keyframe->set_seq(-1);
        sent = true;
        return true;
      },
      [](const v1::KeyframeResult&) {});
  ASSERT_EQ(refused.status.code(), absl::StatusCode::kInvalidArgument) << refused.status;
  httplib::Result r = Get("/metrics", *admin_);
  ASSERT_EQ(r->status, 200) << r->body;
  EXPECT_NE(r->get_header_value("Content-Type").find("text/plain"), std::string::npos);
  // name{labels} value, with every family declared by HELP and TYPE first.
  const std::regex sample(R"(^([a-z_]+)(\{[^}]*\})? (-?[0-9.e+-]+|\+Inf)$)");
  const std::regex type(R"(^# TYPE ([a-z_]+) (counter|gauge|histogram)$)");
  std::map<std::string, std::string> types;
  std::map<std::string, double> values;  // "name{labels}" -> value.
  const std::vector<std::string> lines = absl::StrSplit(r->body, '\n', absl::SkipEmpty());
  for (const std::string& line : lines) {
    std::smatch m;
    if (line.rfind("# HELP ", 0) == 0) continue;
    if (std::regex_match(line, m, type)) {
      types[m[1]] = m[2];
      continue;
    }
    ASSERT_TRUE(std::regex_match(line, m, sample)) << "not Prometheus text: " << line;
    std::string family = m[1];
    for (const char* suffix : {"_bucket", "_sum", "_count"}) {
      const std::string s = suffix;
      if (family.size() > s.size() && family.compare(family.size() - s.size(), s.size(), s) == 0 &&
          types.count(family.substr(0, family.size() - s.size())) > 0) {
        family = family.substr(0, family.size() - s.size());
      }
    }
    EXPECT_EQ(types.count(family), 1u) << "no TYPE before " << line;
    double value = 0;
    ASSERT_TRUE(absl::SimpleAtod(std::string(m[3]), &value)) << line;
    values[std::string(m[1]) + std::string(m[2])] = value;
  }
  // Acks: every keyframe of the replay (the robot's stream), and its latency
  // histogram is cumulative and ends at the count.
  absl::StatusOr<FullGraph> graph = Grpc(*admin_)->GetGraph("lab");
  ASSERT_TRUE(graph.ok());
  EXPECT_EQ(values["loopmap_acks_total{map=\"lab\"}"], graph->nodes.size());
  EXPECT_EQ(values["loopmap_ack_latency_seconds_count{map=\"lab\"}"], graph->nodes.size());
  EXPECT_EQ(values["loopmap_ack_latency_seconds_bucket{map=\"lab\",le=\"+Inf\"}"],
            graph->nodes.size());
  EXPECT_GT(values["loopmap_ack_latency_seconds_sum{map=\"lab\"}"], 0);
  EXPECT_EQ(values["loopmap_keyframes_refused_total{map=\"lab\"}"], 0);
  EXPECT_EQ(values["loopmap_keyframes_refused_total{map=\"other\"}"], 1);
  EXPECT_EQ(values["loopmap_acks_total{map=\"other\"}"], 0);
  double previous = 0;
  for (const char* le : {"0.001", "0.01", "0.1", "1", "10"}) {
    const double bucket =
        values[absl::StrCat("loopmap_ack_latency_seconds_bucket{map=\"lab\",le=\"", le, "\"}")];
    EXPECT_GE(bucket, previous) << le;
    previous = bucket;
  }
  EXPECT_EQ(values["loopmap_nodes{map=\"lab\"}"], graph->nodes.size());
  EXPECT_EQ(values["loopmap_nodes{map=\"other\"}"], 0);
  // Closures by state: what ListClosures says.
  absl::StatusOr<std::vector<v1::Closure>> closures = Grpc(*admin_)->ListClosures("lab");
  ASSERT_TRUE(closures.ok());
  std::map<std::string, double> by_state;
  for (const v1::Closure& closure : *closures) {
    std::string name = v1::ClosureState_Name(closure.state());
    name = absl::AsciiStrToLower(name.substr(std::string("CLOSURE_STATE_").size()));
    ++by_state[name];
  }
  for (const char* state : {"accepted", "pending", "revoked", "rejected", "candidate"}) {
    EXPECT_EQ(values[absl::StrCat("loopmap_closures{map=\"lab\",state=\"", state, "\"}")],
              by_state[state])
        << state;
  }
  EXPECT_EQ(values["loopmap_restorations{map=\"lab\"}"],
            Count("SELECT COUNT(*) FROM restorations JOIN maps USING (map_id) WHERE name = 'lab'"));
  EXPECT_GE(values["loopmap_commits_total{map=\"lab\"}"], 1);
  EXPECT_GT(values["loopmap_database_bytes"], 4096);
  EXPECT_GE(values["loopmap_http_requests_total{code=\"200\"}"], 1);
  // A scoped token sees its map's series only.
  httplib::Result scoped = Get("/metrics", *robot_);
  ASSERT_EQ(scoped->status, 200);
  EXPECT_EQ(scoped->body.find("map=\"other\""), std::string::npos);
  EXPECT_NE(scoped->body.find("map=\"lab\""), std::string::npos);
}

}  // namespace
}  // namespace loopmap
