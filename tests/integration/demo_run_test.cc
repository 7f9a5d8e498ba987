// `make demo`'s run through the real binaries: `loopmap simulate --world loop
// --seed 1` streamed by `loopmap replay` into a real loopmapd run with
// --reregister-validated on. Its image closures below 100 inliers are
// detected position-only and held pending; the ones validation accepts are
// registered again from both panoramas and their metric pose joins the graph
// as a loop edge (issue 16 item 4). Checks that edge against the simulator's
// ground truth, and the map's accuracy the issue asks of the demo (map RMSE
// below 0.55 m, no false closure; 0.71 m while validated closures keep their
// position-only pose, as they do by default).
#include <cmath>
#include <fstream>
#include <map>
#include <memory>
#include <regex>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "core/types.h"
#include "gtest/gtest.h"
#include "nlohmann/json.hpp"
#include "tests/testing/server_test.h"

namespace loopmap {
namespace {

using ::loopmap::testing::CommandResult;

std::string Describe(const CommandResult& r) {
  return absl::StrCat(r.status.ToString(), "\n--- stdout:\n", r.out.substr(0, 3000),
                      "\n--- stderr:\n", r.err.substr(0, 3000));
}

// keyframes.csv's ground truth by seq (= node id for the one robot).
std::map<int64_t, Pose2> Truth(const std::string& csv) {
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);  // Header: seq,...,gt_x,gt_y,gt_theta last.
  std::map<int64_t, Pose2> truth;
  while (std::getline(in, line)) {
    const std::vector<std::string> f = absl::StrSplit(line, ',');
    if (f.size() < 11) continue;
    truth[std::stoll(f[0])] = {std::stod(f[8]), std::stod(f[9]), std::stod(f[10])};
  }
  return truth;
}

// loopmapd --reregister-validated on (off by default: engine_options.h).
class DemoRunTest : public testing::ServerTest {
 protected:
  DemoRunTest() : ServerTest("loopmap-demo-run") {}
  void SetUp() override {
    testing::LoopmapdOptions options;
    options.db = dir_ / "loopmap.db";
    options.extra_flags = {"--reregister-validated", "on"};
    absl::StatusOr<std::unique_ptr<testing::LoopmapdProcess>> server =
        testing::LoopmapdProcess::Start(options);
    ASSERT_TRUE(server.ok()) << server.status();
    server_ = *std::move(server);
  }
};

TEST_F(DemoRunTest, ValidatedClosuresGetTheirMetricPoseAndTheMapBeatsHalfAMetre) {
  const std::string log = (dir_ / "log").string();
  const CommandResult simulated = Run({"simulate", "--out", log, "--world", "loop", "--seed", "1"});
  ASSERT_TRUE(simulated.status.success()) << Describe(simulated);
  ASSERT_TRUE(Run({"map", "create", "demo"}).status.success());
  const CommandResult replay = Run({"replay", "--quiet", "--map", "demo", log});
  ASSERT_TRUE(replay.status.success()) << Describe(replay);

  std::smatch m;
  ASSERT_TRUE(std::regex_search(replay.out, m, std::regex(R"(map RMSE ([0-9.]+) m \(max)")))
      << replay.out;
  EXPECT_LT(std::stod(m[1]), 0.55) << replay.out;
  ASSERT_TRUE(
      std::regex_search(replay.out, m, std::regex(R"(false \(> 2 m apart in truth\): (\d+))")))
      << replay.out;
  EXPECT_EQ(std::stoi(m[1]), 0) << replay.out;

  const CommandResult closures = Run({"closures", "--map", "demo", "--json"});
  ASSERT_TRUE(closures.status.success()) << Describe(closures);
  const nlohmann::json cj = nlohmann::json::parse(closures.out, nullptr, false);
  const nlohmann::json& list = cj.is_object() ? cj["closures"] : cj;
  ASSERT_TRUE(list.is_array()) << closures.out;
  // (matched, query) of every validated, re-registered closure.
  std::vector<std::pair<int64_t, int64_t>> reregistered;
  for (const nlohmann::json& c : list) {
    const std::string reason = c.value("reason", "");
    if (reason.find("re-registered: metric pose") == std::string::npos) continue;
    EXPECT_EQ(c.value("state", ""), "accepted") << c.dump();
    EXPECT_NE(reason.find("validated at attempt"), std::string::npos) << reason;
    reregistered.emplace_back(c.value("matched_node", int64_t{-1}),
                              c.value("query_node", int64_t{-1}));
  }
  ASSERT_GE(reregistered.size(), 2u) << closures.out;

  const CommandResult graph = Run({"graph", "--map", "demo", "--json"});
  ASSERT_TRUE(graph.status.success()) << Describe(graph);
  const nlohmann::json gj = nlohmann::json::parse(graph.out, nullptr, false);
  ASSERT_TRUE(gj.is_object()) << graph.out.substr(0, 500);
  const std::map<int64_t, Pose2> truth = Truth(log + "/keyframes.csv");
  for (const auto& [matched, query] : reregistered) {
    SCOPED_TRACE(absl::StrCat("closure ", query, " ~ ", matched));
    ASSERT_TRUE(truth.count(matched) && truth.count(query));
    const Pose2 expected = Between(truth.at(matched), truth.at(query));
    // Both edges are in the graph: the position-only one the closure was
    // detected with (x = y = 0) and the metric one the validator added.
    int position_only = 0, metric = 0;
    for (const nlohmann::json& e : gj["edges"]) {
      if (e.value("kind", "") != "loop" || e.value("from", int64_t{-1}) != matched ||
          e.value("to", int64_t{-1}) != query) {
        continue;
      }
      const nlohmann::json& z = e["measurement"];
      const double x = z.value("x", 0.0), y = z.value("y", 0.0), theta = z.value("theta", 0.0);
      if (x == 0.0 && y == 0.0) {
        ++position_only;
        continue;
      }
      ++metric;
      EXPECT_LT(std::hypot(x - expected.x, y - expected.y), 0.05)
          << "metric (" << x << ", " << y << ") vs truth (" << expected.x << ", " << expected.y
          << ")";
      EXPECT_LT(std::abs(WrapAngle(theta - expected.theta)), 0.05);
      EXPECT_LT(e.value("variance", 1.0), 0.1) << e.dump();
    }
    EXPECT_EQ(position_only, 1);
    EXPECT_EQ(metric, 1);
  }

  // The added edges are stored like any other: a crashed server reopens the
  // same graph.
  ASSERT_TRUE(server_->Kill().ok());
  ASSERT_TRUE(server_->Restart().ok());
  const CommandResult reopened = Run({"graph", "--map", "demo", "--json"});
  ASSERT_TRUE(reopened.status.success()) << Describe(reopened);
  EXPECT_EQ(nlohmann::json::parse(reopened.out, nullptr, false), gj);

  // Rolling the first re-registered closure back replays without it: the
  // validator never runs, so neither of its edges is left.
  int64_t closure_id = -1;
  for (const nlohmann::json& c : list) {
    if (c.value("query_node", int64_t{-1}) == reregistered[0].second &&
        c.value("matched_node", int64_t{-1}) == reregistered[0].first) {
      closure_id = c.value("id", int64_t{-1});
    }
  }
  ASSERT_GE(closure_id, 0);
  const CommandResult rollback =
      Run({"rollback", "--map", "demo", "--closure", absl::StrCat(closure_id), "--reason", "test"});
  ASSERT_TRUE(rollback.status.success()) << Describe(rollback);
  const CommandResult after = Run({"graph", "--map", "demo", "--json"});
  ASSERT_TRUE(after.status.success()) << Describe(after);
  const nlohmann::json aj = nlohmann::json::parse(after.out, nullptr, false);
  ASSERT_TRUE(aj.is_object());
  for (const nlohmann::json& e : aj["edges"]) {
    EXPECT_FALSE(e.value("kind", "") == "loop" &&
                 e.value("from", int64_t{-1}) == reregistered[0].first &&
                 e.value("to", int64_t{-1}) == reregistered[0].second)
        << e.dump();
  }
}

}  // namespace
}  // namespace loopmap
