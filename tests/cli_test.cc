// The `loopmap` CLI end to end against a real loopmapd: simulate the default
// world, replay it, read the map back through every read command, check the
// result against the simulator's ground truth, and check the error paths
// (exit codes and one-line messages, DESIGN.md section 2), including a server
// that dies in the middle of a replay.
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <regex>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "client/keyframe_log.h"
#include "client/map_client.h"
#include "core/appearance/laser/testing/synthetic_scans.h"
#include "gtest/gtest.h"
#include "nlohmann/json.hpp"
#include "opencv2/core.hpp"
#include "opencv2/imgcodecs.hpp"
#include "tests/testing/cli_runner.h"
#include "tests/testing/loopmapd_process.h"
#include "tests/testing/temp_dir.h"

namespace loopmap {
namespace {

using ::loopmap::testing::ChildProcess;
using ::loopmap::testing::CommandResult;
using ::loopmap::testing::LoopmapdOptions;
using ::loopmap::testing::LoopmapdProcess;
using ::loopmap::testing::TempDir;

constexpr char kMap[] = "lab";
constexpr int kSimKeyframes = 87;  // Default world "loop", seed 1, 1 m apart.

std::string Describe(const CommandResult& r) {
  return absl::StrCat(r.status.ToString(), "\n--- stdout:\n", r.out.substr(0, 2000),
                      "\n--- stderr:\n", r.err.substr(0, 2000));
}

int CountLines(const std::string& text) {
  int lines = 0;
  for (char c : text) lines += c == '\n';
  return lines;
}

nlohmann::json ParseJson(const std::string& text) {
  return nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
}

// One simulated log, one server and one replay, shared by the tests of a
// process (ctest runs each test in its own process).
struct Shared {
  std::unique_ptr<TempDir> dir;
  std::filesystem::path sim;
  std::unique_ptr<LoopmapdProcess> server;
  CommandResult simulate;
  CommandResult replay;
  std::vector<KeyframeLogRow> rows;
  std::string setup_error;  // Empty when everything above worked.
};

class CliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    shared_ = new Shared;
    shared_->setup_error = Prepare(*shared_);
  }
  static void TearDownTestSuite() {
    delete shared_;
    shared_ = nullptr;
  }

  static std::string Prepare(Shared& s) {
    s.dir = std::make_unique<TempDir>("loopmap-cli");
    s.sim = s.dir->path() / "sim";
    absl::StatusOr<CommandResult> simulate =
        testing::RunLoopmap("", {"simulate", "--out", s.sim.string()}, s.dir->path());
    if (!simulate.ok()) return simulate.status().ToString();
    s.simulate = *simulate;
    if (!s.simulate.status.success()) return "simulate failed: " + Describe(s.simulate);
    absl::StatusOr<std::vector<KeyframeLogRow>> rows = ReadKeyframeLog(s.sim);
    if (!rows.ok()) return rows.status().ToString();
    s.rows = *rows;

    LoopmapdOptions options;
    options.db = s.dir->path() / "loopmap.db";
    absl::StatusOr<std::unique_ptr<LoopmapdProcess>> server = LoopmapdProcess::Start(options);
    if (!server.ok()) return server.status().ToString();
    s.server = *std::move(server);
    absl::StatusOr<CommandResult> create =
        testing::RunLoopmap(s.server->address(), {"map", "create", kMap}, s.dir->path());
    if (!create.ok()) return create.status().ToString();
    if (!create->status.success()) return "map create failed: " + Describe(*create);
    absl::StatusOr<CommandResult> replay = testing::RunLoopmap(
        s.server->address(), {"replay", "--map", kMap, s.sim.string()}, s.dir->path());
    if (!replay.ok()) return replay.status().ToString();
    s.replay = *replay;
    return "";
  }

  void SetUp() override {
    ASSERT_NE(shared_, nullptr);
    ASSERT_EQ(shared_->setup_error, "");
  }

  static absl::StatusOr<CommandResult> Cli(const std::vector<std::string>& args) {
    return testing::RunLoopmap(shared_->server->address(), args, shared_->dir->path());
  }

  // Runs a command that must succeed and returns its stdout.
  static std::string CliOk(const std::vector<std::string>& args) {
    absl::StatusOr<CommandResult> r = Cli(args);
    EXPECT_TRUE(r.ok()) << r.status();
    if (!r.ok()) return "";
    EXPECT_TRUE(r->status.success()) << absl::StrJoin(args, " ") << ": " << Describe(*r);
    return r->out;
  }

  static nlohmann::json Graph() { return ParseJson(CliOk({"graph", "--map", kMap, "--json"})); }

  static Shared* shared_;
};

Shared* CliTest::shared_ = nullptr;

TEST_F(CliTest, SimulateWritesTheDefaultWorldWithGroundTruth) {
  EXPECT_NE(shared_->simulate.out.find(absl::StrCat("wrote ", kSimKeyframes, " keyframes")),
            std::string::npos)
      << shared_->simulate.out;
  ASSERT_EQ(shared_->rows.size(), static_cast<size_t>(kSimKeyframes));
  for (const KeyframeLogRow& row : shared_->rows) {
    ASSERT_TRUE(row.ground_truth.has_value()) << "seq " << row.seq;
    ASSERT_FALSE(row.image_path.empty()) << "seq " << row.seq;
    EXPECT_TRUE(std::filesystem::exists(shared_->sim / row.image_path)) << row.image_path;
  }
}

TEST_F(CliTest, ReplayAcksEveryKeyframeAndPrintsTheLastAckedSeq) {
  const CommandResult& replay = shared_->replay;
  ASSERT_TRUE(replay.status.success()) << Describe(replay);
  EXPECT_NE(replay.out.find(absl::StrCat("sent ", kSimKeyframes, ", acked ", kSimKeyframes)),
            std::string::npos)
      << replay.out;
  EXPECT_NE(replay.out.find(absl::StrCat("last acked seq ", kSimKeyframes - 1)), std::string::npos)
      << replay.out;
}

// Relaxation after true closures must beat dead reckoning.
TEST_F(CliTest, ReplayedMapIsCloserToGroundTruthThanOdometry) {
  const std::regex pattern(
      R"(trajectory error over (\d+) nodes: odometry RMSE ([0-9.]+) m \(max [0-9.]+\), )"
      R"(map RMSE ([0-9.]+) m)");
  std::smatch match;
  ASSERT_TRUE(std::regex_search(shared_->replay.out, match, pattern)) << shared_->replay.out;
  const int compared = std::stoi(match[1]);
  const double odometry_rmse = std::stod(match[2]), map_rmse = std::stod(match[3]);
  std::printf("trajectory error over %d nodes: odometry RMSE %.3f m, map RMSE %.3f m\n", compared,
              odometry_rmse, map_rmse);
  EXPECT_EQ(compared, kSimKeyframes);
  EXPECT_GT(odometry_rmse, 0.0);
  EXPECT_LT(map_rmse, odometry_rmse);
}

TEST_F(CliTest, MapListJsonCountsTheReplayedNodes) {
  const nlohmann::json maps = ParseJson(CliOk({"map", "list", "--json"}));
  ASSERT_TRUE(maps.is_array()) << maps;
  ASSERT_EQ(maps.size(), 1u) << maps;
  EXPECT_EQ(maps[0]["name"], kMap);
  EXPECT_EQ(maps[0]["node_count"], kSimKeyframes);
  EXPECT_GE(maps[0]["head_version"].get<int64_t>(), kSimKeyframes);
  EXPECT_GE(maps[0]["closure_count"].get<int64_t>(), 1);
  // The table form lists the same map.
  EXPECT_NE(CliOk({"map", "list"}).find(kMap), std::string::npos);
}

TEST_F(CliTest, GraphJsonListsEveryNodeWithItsSeqPoseAndVarianceAndEveryEdge) {
  const nlohmann::json graph = Graph();
  ASSERT_TRUE(graph.is_object()) << "graph --json is not a JSON object";
  ASSERT_TRUE(graph["nodes"].is_array());
  ASSERT_EQ(graph["nodes"].size(), static_cast<size_t>(kSimKeyframes));
  std::vector<bool> seen(kSimKeyframes, false);
  for (const nlohmann::json& node : graph["nodes"]) {
    ASSERT_TRUE(node.contains("id") && node["id"].is_number_integer()) << node;
    ASSERT_TRUE(node.contains("seq") && node["seq"].is_number_integer()) << node;
    ASSERT_TRUE(node["pose"].is_object()) << node;
    for (const char* key : {"x", "y", "theta"}) {
      ASSERT_TRUE(node["pose"][key].is_number()) << node;
      EXPECT_TRUE(std::isfinite(node["pose"][key].get<double>())) << node;
    }
    ASSERT_TRUE(node["variance"].is_number()) << node;
    EXPECT_GE(node["variance"].get<double>(), 0.0) << node;
    const int64_t seq = node["seq"];
    ASSERT_TRUE(seq >= 0 && seq < kSimKeyframes) << node;
    EXPECT_FALSE(seen[static_cast<size_t>(seq)]) << "seq " << seq << " twice";
    seen[static_cast<size_t>(seq)] = true;
  }
  ASSERT_TRUE(graph["edges"].is_array());
  EXPECT_GE(graph["edges"].size(), static_cast<size_t>(kSimKeyframes - 1));
  int loops = 0;
  for (const nlohmann::json& edge : graph["edges"]) {
    ASSERT_TRUE(edge["from"].is_number_integer() && edge["to"].is_number_integer()) << edge;
    ASSERT_TRUE(edge["measurement"].is_object()) << edge;
    loops += edge["kind"] == "loop";
  }
  EXPECT_GE(loops, 1);
}

TEST_F(CliTest, GraphG2oHasAVertexPerNodeAndAnEdgePerEdge) {
  const nlohmann::json graph = Graph();
  ASSERT_TRUE(graph.is_object());
  const std::string g2o = CliOk({"graph", "--map", kMap, "--g2o"});
  size_t vertices = 0, edges = 0;
  for (absl::string_view line : absl::StrSplit(g2o, '\n', absl::SkipEmpty())) {
    const std::vector<std::string> fields = absl::StrSplit(line, ' ', absl::SkipEmpty());
    if (fields[0] == "VERTEX_SE2") {
      ++vertices;
      EXPECT_EQ(fields.size(), 5u) << line;
    } else if (fields[0] == "EDGE_SE2") {
      ++edges;
      EXPECT_EQ(fields.size(), 12u) << line;  // id id x y theta + 6 information entries.
    } else {
      ADD_FAILURE() << "unexpected g2o line: " << line;
    }
  }
  EXPECT_EQ(vertices, graph["nodes"].size());
  EXPECT_EQ(edges, graph["edges"].size());
}

// No false closure: every accepted closure joins places less than 2 m apart
// in the simulator's ground truth.
TEST_F(CliTest, ClosuresJsonListsOnlyTrueAcceptedClosures) {
  const nlohmann::json graph = Graph();
  ASSERT_TRUE(graph.is_object());
  std::map<int64_t, int64_t> seq_of_node;
  for (const nlohmann::json& node : graph["nodes"]) seq_of_node[node["id"]] = node["seq"];
  std::map<int64_t, Pose2> truth_of_seq;
  for (const KeyframeLogRow& row : shared_->rows) truth_of_seq[row.seq] = *row.ground_truth;

  const nlohmann::json closures = ParseJson(CliOk({"closures", "--map", kMap, "--json"}));
  ASSERT_TRUE(closures.is_array());
  int accepted = 0;
  double worst_m = 0;
  for (const nlohmann::json& closure : closures) {
    for (const char* key : {"id", "query_node", "matched_node", "state", "scores"}) {
      ASSERT_TRUE(closure.contains(key)) << key << " missing in " << closure;
    }
    ASSERT_TRUE(closure["scores"].is_object()) << closure;
    if (closure["state"] != "accepted") continue;
    ++accepted;
    const Pose2& query = truth_of_seq.at(seq_of_node.at(closure["query_node"]));
    const Pose2& matched = truth_of_seq.at(seq_of_node.at(closure["matched_node"]));
    const double distance_m = std::hypot(query.x - matched.x, query.y - matched.y);
    worst_m = std::max(worst_m, distance_m);
    EXPECT_LT(distance_m, 2.0) << "false closure " << closure["id"] << ": nodes "
                               << closure["query_node"] << " and " << closure["matched_node"]
                               << " are " << distance_m << " m apart in ground truth";
  }
  std::printf("%d accepted closures; largest ground-truth gap %.2f m\n", accepted, worst_m);
  EXPECT_GE(accepted, 1);
  // The table form shows the same number of rows (plus a header).
  EXPECT_EQ(CountLines(CliOk({"closures", "--map", kMap})), 1 + static_cast<int>(closures.size()));
}

TEST_F(CliTest, ClosureShowJsonHasTheClosureAndItsAudit) {
  const nlohmann::json closures = ParseJson(CliOk({"closures", "--map", kMap, "--json"}));
  ASSERT_TRUE(closures.is_array());
  ASSERT_FALSE(closures.empty());
  const int64_t id = closures[0]["id"];
  const nlohmann::json shown =
      ParseJson(CliOk({"closure", "show", "--map", kMap, std::to_string(id), "--json"}));
  ASSERT_TRUE(shown.is_object());
  EXPECT_EQ(shown["closure"]["id"], id);
  EXPECT_EQ(shown["closure"]["query_node"], closures[0]["query_node"]);
  ASSERT_TRUE(shown["audit"].is_array());
  ASSERT_FALSE(shown["audit"].empty());
  bool mentions_matched = false;
  for (const nlohmann::json& record : shown["audit"]) {
    EXPECT_EQ(record["query_node"], closures[0]["query_node"]) << record;
    mentions_matched |= record["candidate_node"] == closures[0]["matched_node"];
  }
  EXPECT_TRUE(mentions_matched) << "the audit does not show the accepted candidate";
  // Its history starts with its creation, by the detector that made it, and
  // ends in its state.
  ASSERT_FALSE(shown["transitions"].empty());
  EXPECT_TRUE(shown["transitions"][0]["from"].is_null());
  EXPECT_EQ(shown["transitions"].back()["to"], closures[0]["state"]);
  EXPECT_FALSE(shown["transitions"][0]["actor"].get<std::string>().empty());
  const std::string text = CliOk({"closure", "show", "--map", kMap, std::to_string(id)});
  EXPECT_NE(text.find("closure"), std::string::npos);
  EXPECT_NE(text.find("(created)"), std::string::npos) << text;
}

TEST_F(CliTest, MapRenderWritesADecodablePngWithGroundTruth) {
  const std::filesystem::path png = shared_->dir->path() / "map.png";
  const std::string out =
      CliOk({"map", "render", "--map", kMap, "--out", png.string(), "--gt", shared_->sim.string()});
  EXPECT_NE(out.find("wrote"), std::string::npos) << out;
  ASSERT_TRUE(std::filesystem::exists(png));
  EXPECT_GT(std::filesystem::file_size(png), 5'000u);
  const cv::Mat image = cv::imread(png.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(image.empty()) << "OpenCV cannot decode " << png;
  EXPECT_GE(image.cols, 200);
  EXPECT_GE(image.rows, 200);
  cv::Scalar mean, stddev;
  cv::meanStdDev(image, mean, stddev);
  EXPECT_GT(stddev[0] + stddev[1] + stddev[2], 5.0) << "the picture is (nearly) one colour";
}

TEST_F(CliTest, VersionsListsAVersionPerChange) {
  const std::string text = CliOk({"versions", "--map", kMap});
  EXPECT_GE(CountLines(text), kSimKeyframes);
  const nlohmann::json versions = ParseJson(CliOk({"versions", "--map", kMap, "--json"}));
  ASSERT_TRUE(versions.is_array());
  ASSERT_GE(versions.size(), static_cast<size_t>(kSimKeyframes));
  for (size_t i = 1; i < versions.size(); ++i) {
    EXPECT_LT(versions[i]["parent"].get<int64_t>(), versions[i]["version"].get<int64_t>())
        << versions[i];
  }
}

// ---------------------------------------------------------------------------
// Error paths.

void ExpectOneLineFailure(const absl::StatusOr<CommandResult>& r, const std::string& names) {
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_FALSE(r->status.success()) << Describe(*r);
  EXPECT_TRUE(r->status.exited) << Describe(*r);
  EXPECT_EQ(CountLines(r->err), 1) << "want one line on stderr: " << Describe(*r);
  EXPECT_NE(r->err.find(names), std::string::npos) << Describe(*r);
}

TEST_F(CliTest, UnknownMapFailsWithOneLineNamingTheMap) {
  ExpectOneLineFailure(Cli({"graph", "--map", "atlantis"}), "atlantis");
  ExpectOneLineFailure(Cli({"graph", "--map", "atlantis", "--json"}), "atlantis");
  ExpectOneLineFailure(Cli({"closures", "--map", "atlantis"}), "atlantis");
  ExpectOneLineFailure(Cli({"versions", "--map", "atlantis"}), "atlantis");
  ExpectOneLineFailure(Cli({"closure", "show", "--map", "atlantis", "1"}), "atlantis");
  ExpectOneLineFailure(Cli({"map", "render", "--map", "atlantis", "--out",
                            (shared_->dir->path() / "never.png").string()}),
                       "atlantis");
  EXPECT_FALSE(std::filesystem::exists(shared_->dir->path() / "never.png"));
}

TEST_F(CliTest, ReplayIntoAnUnknownMapFailsAndAcksNothing) {
  absl::StatusOr<CommandResult> r = Cli({"replay", "--map", "atlantis", shared_->sim.string()});
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_FALSE(r->status.success()) << Describe(*r);
  EXPECT_NE(r->out.find("last acked seq -1"), std::string::npos) << Describe(*r);
  // The error is the last line on stderr (after the "replaying ..." banner).
  const std::vector<std::string> lines = absl::StrSplit(r->err, '\n', absl::SkipEmpty());
  ASSERT_FALSE(lines.empty());
  EXPECT_NE(lines.back().find("atlantis"), std::string::npos) << Describe(*r);
}

TEST_F(CliTest, NoServerListeningFailsWithOneLine) {
  absl::StatusOr<int> port = testing::UnusedLoopbackPort();
  ASSERT_TRUE(port.ok()) << port.status();
  const std::string nowhere = absl::StrCat("127.0.0.1:", *port);
  ExpectOneLineFailure(testing::RunLoopmap(nowhere, {"map", "list"}, shared_->dir->path()),
                       nowhere);
  ExpectOneLineFailure(
      testing::RunLoopmap(nowhere, {"graph", "--map", kMap, "--json"}, shared_->dir->path()),
      nowhere);
  absl::StatusOr<CommandResult> replay = testing::RunLoopmap(
      nowhere, {"replay", "--map", kMap, shared_->sim.string()}, shared_->dir->path());
  ASSERT_TRUE(replay.ok()) << replay.status();
  EXPECT_FALSE(replay->status.success()) << Describe(*replay);
  EXPECT_NE(replay->out.find("last acked seq -1"), std::string::npos) << Describe(*replay);
}

TEST_F(CliTest, UnknownFlagsAndCommandsAreUsageErrors) {
  absl::StatusOr<CommandResult> with_value = Cli({"map", "list", "--bogus", "1"});
  ASSERT_TRUE(with_value.ok());
  EXPECT_EQ(with_value->status.code, 2) << Describe(*with_value);
  EXPECT_NE(with_value->err.find("--bogus"), std::string::npos) << Describe(*with_value);

  absl::StatusOr<CommandResult> switch_like = Cli({"graph", "--map", kMap, "--jsn"});
  ASSERT_TRUE(switch_like.ok());
  EXPECT_FALSE(switch_like->status.success()) << Describe(*switch_like);
  EXPECT_NE(switch_like->err.find("--jsn"), std::string::npos) << Describe(*switch_like);
  EXPECT_TRUE(switch_like->out.empty()) << "a typo must not print a graph: " << switch_like->out;

  absl::StatusOr<CommandResult> command = Cli({"frobnicate"});
  ASSERT_TRUE(command.ok());
  EXPECT_EQ(command->status.code, 2) << Describe(*command);

  absl::StatusOr<CommandResult> no_command = Cli({});
  ASSERT_TRUE(no_command.ok());
  EXPECT_FALSE(no_command->status.success()) << Describe(*no_command);
}

// A small CARMEN log: 90 scans 0.1 m apart along a line through the
// simulator's irregular room, its ODOM the true poses.
std::filesystem::path WriteCarmenLog(const std::filesystem::path& path) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  EXPECT_NE(f, nullptr);
  for (int i = 0; i < 90; ++i) {
    const Pose2 pose{-3.0 + 0.1 * i, 0.5, 0.05};
    const double stamp = 0.2 * i;
    std::fprintf(f, "ODOM %.4f %.4f %.4f 0 0 0 %.3f host %.3f\n", pose.x, pose.y, pose.theta, stamp,
                 stamp);
    const testing::SyntheticScan scan = testing::RayCast(testing::IrregularRoom(), pose);
    std::fprintf(f, "FLASER %zu", scan.ranges.size());
    for (float r : scan.ranges) std::fprintf(f, " %.3f", r > 0 ? r : 81.83f);
    std::fprintf(f, " %.4f %.4f %.4f %.4f %.4f %.4f %.3f host %.3f\n", pose.x, pose.y, pose.theta,
                 pose.x, pose.y, pose.theta, stamp, stamp);
  }
  std::fclose(f);
  return path;
}

double OdometryRmse(const std::string& out) {
  std::smatch m;
  if (!std::regex_search(out, m, std::regex(R"(odometry RMSE ([0-9.]+) m)"))) return -1;
  return std::stod(m[1]);
}

// --odometry-drift corrupts a CARMEN log's odometry like wheel odometry,
// seeded; the log's own odometry is the truth here, so its error is zero
// without drift; --out draws the map. A level out of range is refused by
// name before anything is streamed.
TEST_F(CliTest, ReplayDriftsACarmenLogsOdometryBySeedAndDrawsTheMap) {
  const std::filesystem::path log = WriteCarmenLog(shared_->dir->path() / "line.log");
  CliOk({"map", "create", "carmen-given"});
  const std::string given =
      CliOk({"replay", "--map", "carmen-given", "--format", "carmen", "--quiet", log.string()});
  EXPECT_NEAR(OdometryRmse(given), 0.0, 1e-3) << given;
  CliOk({"map", "create", "carmen-drift"});
  absl::StatusOr<CommandResult> drifted = Cli(
      {"replay", "--map", "carmen-drift", "--format", "carmen", "--quiet", "--odometry-drift",
       "0.05", "--seed", "2", "--out", (shared_->dir->path() / "line.png").string(), log.string()});
  ASSERT_TRUE(drifted.ok() && drifted->status.success()) << Describe(*drifted);
  // --out draws the final map over the log's poses.
  const cv::Mat picture = cv::imread((shared_->dir->path() / "line.png").string());
  ASSERT_FALSE(picture.empty()) << Describe(*drifted);
  EXPECT_GT(picture.cols, 100);
  EXPECT_GT(OdometryRmse(drifted->out), 0.005) << drifted->out;
  EXPECT_NE(drifted->err.find("odometry drift 0.05, seed 2"), std::string::npos) << drifted->err;

  CliOk({"map", "create", "carmen-bad"});
  absl::StatusOr<CommandResult> bad = Cli({"replay", "--map", "carmen-bad", "--format", "carmen",
                                           "--odometry-drift", "0.9", log.string()});
  ASSERT_TRUE(bad.ok());
  EXPECT_FALSE(bad->status.success()) << Describe(*bad);
  EXPECT_NE(bad->err.find("odometry drift"), std::string::npos) << Describe(*bad);
  const nlohmann::json maps = ParseJson(CliOk({"map", "list", "--json"}));
  bool found = false;
  for (const nlohmann::json& map : maps) {
    if (map.value("name", "") != "carmen-bad") continue;
    found = true;
    EXPECT_EQ(map.value("node_count", -1), 0) << map.dump();
  }
  EXPECT_TRUE(found) << maps.dump();
}

// ---------------------------------------------------------------------------
// A server that dies during a replay.

// A long log of image keyframes without depth: the simulated panoramas again
// and again along a straight odometry track, so a replay lasts long enough
// to be interrupted.
std::filesystem::path WriteLongLog(const std::filesystem::path& sim,
                                   const std::vector<KeyframeLogRow>& sim_rows,
                                   const std::filesystem::path& dir, int keyframes) {
  std::filesystem::create_directories(dir);
  std::filesystem::create_directory_symlink(sim / "images", dir / "images");
  std::vector<KeyframeLogRow> rows;
  for (int i = 0; i < keyframes; ++i) {
    KeyframeLogRow row;
    row.seq = i;
    row.stamp = 2.0 * i;
    row.odom = {1.0 * i, 0.0, 0.0};
    row.image_path = sim_rows[static_cast<size_t>(i) % sim_rows.size()].image_path;
    rows.push_back(row);
  }
  const absl::Status written = WriteKeyframeLog(dir, rows);
  EXPECT_TRUE(written.ok()) << written;
  return dir;
}

TEST_F(CliTest, ReplayPrintsTheLastAckedSeqWhenTheServerDiesMidStream) {
  constexpr int kKeyframes = 3000;
  const std::filesystem::path log =
      WriteLongLog(shared_->sim, shared_->rows, shared_->dir->path() / "long", kKeyframes);

  LoopmapdOptions options;
  options.db = shared_->dir->path() / "dying.db";
  absl::StatusOr<std::unique_ptr<LoopmapdProcess>> started = LoopmapdProcess::Start(options);
  ASSERT_TRUE(started.ok()) << started.status();
  LoopmapdProcess& server = **started;
  ASSERT_TRUE(MapClient(server.NewChannel()).CreateMap("long").ok());

  absl::StatusOr<std::unique_ptr<ChildProcess>> replay = ChildProcess::Spawn(
      {testing::BinaryPath("loopmap").string(), "--server", server.address(), "replay", "--map",
       "long", log.string()},
      shared_->dir->path() / "long-replay.stdout", shared_->dir->path() / "long-replay.stderr");
  ASSERT_TRUE(replay.ok()) << replay.status();
  // The first progress line means acks are flowing; then the server dies.
  absl::StatusOr<std::string> progress = (*replay)->WaitForOutput(
      ChildProcess::Stream::kStderr,
      [](const std::string& err) { return err.find("acked seq") != std::string::npos; },
      std::chrono::seconds(120));
  ASSERT_TRUE(progress.ok()) << progress.status();
  ASSERT_TRUE(server.Kill().ok());

  absl::StatusOr<testing::ExitStatus> exit = (*replay)->Wait(std::chrono::seconds(60));
  ASSERT_TRUE(exit.ok()) << exit.status();
  const std::string out = (*replay)->ReadStdout();
  EXPECT_TRUE(exit->exited) << exit->ToString();
  EXPECT_NE(exit->code, 0) << "replay must fail when the server dies; stdout: " << out;
  std::smatch match;
  const std::regex last_acked(R"(last acked seq (-?\d+))");
  ASSERT_TRUE(std::regex_search(out, match, last_acked)) << out;
  const int64_t last = std::stoll(match[1]);
  std::printf(
      "replay of %d keyframes: server killed after the first progress line; replay "
      "printed last acked seq %lld\n",
      kKeyframes, static_cast<long long>(last));
  EXPECT_GE(last, 0);
  EXPECT_LT(last, kKeyframes - 1) << "the kill was not mid-stream";
  EXPECT_NE((*replay)->ReadStderr().find("loopmap:"), std::string::npos)
      << "no error message: " << (*replay)->ReadStderr();

  // Every keyframe up to the printed seq survived the crash.
  ASSERT_TRUE(server.Restart().ok());
  absl::StatusOr<FullGraph> graph = MapClient(server.NewChannel()).GetGraph("long");
  ASSERT_TRUE(graph.ok()) << graph.status();
  std::vector<bool> stored(kKeyframes, false);
  for (const v1::GraphNode& node : graph->nodes) stored.at(static_cast<size_t>(node.seq())) = true;
  for (int64_t seq = 0; seq <= last; ++seq) {
    ASSERT_TRUE(stored[static_cast<size_t>(seq)]) << "acked seq " << seq << " was lost";
  }
}

}  // namespace
}  // namespace loopmap
