// The paper's two experiments in spirit (issue 5, item 7), replayed by the
// closed-loop simulated robot against a real loopmapd (default validation:
// image closures below 100 inliers pending, judged by matches of >= 100) on
// world "aliased-near":
//   Experiment 1 (seed 3, 32 keyframes): at keyframe 22 the detector accepts
//     a false closure (38 inliers, so pending) to a look-alike 1.4 m away in
//     truth; the robot is sent to validate it, the next keyframe matches a
//     node far from where the closure puts it, the closure is invalidated and
//     the map restored (the ack carries a revocation), with the reason in the
//     audit.
//   Experiment 2 (seed 20, 150 keyframes): many valid closures, some held
//     for validation and validated, no restoration and no false closure.
//     (Seed 12 until closures got metric poses from depth: with them its
//     robot never doubts a closure, so nothing is held for validation.)
// Each run takes about two seconds.
#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "gtest/gtest.h"
#include "nlohmann/json.hpp"
#include "tests/testing/server_test.h"

namespace loopmap {
namespace {

using ::loopmap::testing::CommandResult;

using CsvRow = std::vector<std::string>;

// Rows of a CSV written by `loopmap sim` (header dropped), split on commas.
std::vector<CsvRow> ReadCsv(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::string line;
  std::vector<CsvRow> rows;
  std::getline(in, line);
  while (std::getline(in, line)) rows.push_back(absl::StrSplit(line, ','));
  return rows;
}

class PaperExperimentsTest : public testing::ServerTest {
 protected:
  PaperExperimentsTest() : ServerTest("loopmap-paper") {}

  // Runs the robot and returns its JSON summary (null on failure).
  nlohmann::json Sim(const std::string& map, int seed, int steps) {
    const CommandResult r =
        Run({"sim", "--map", map, "--world", "aliased-near", "--seed", absl::StrCat(seed),
             "--steps", absl::StrCat(steps), "--quiet", "--out", (dir_ / map).string()});
    EXPECT_TRUE(r.status.success()) << r.err;
    const std::vector<std::string> lines = absl::StrSplit(r.out, '\n', absl::SkipEmpty());
    if (lines.empty()) return nullptr;
    return nlohmann::json::parse(lines.back(), nullptr, false);
  }
};

TEST_F(PaperExperimentsTest, Experiment1FalseClosurePendingInvalidatedAndRestored) {
  const nlohmann::json s = Sim("exp1", 3, 32);
  ASSERT_TRUE(s.is_object());
  EXPECT_EQ(s.value("keyframes", 0), 32);
  EXPECT_EQ(s.value("restorations", 0), 1) << s.dump();
  EXPECT_EQ(s.value("closures_revoked", 0), 1) << s.dump();
  EXPECT_EQ(s.value("false_closures_revoked", 0), 1) << s.dump();
  EXPECT_EQ(s.value("true_closures_revoked", -1), 0) << s.dump();
  EXPECT_GE(s.value("validation_keyframes", 0), 1) << s.dump();

  // The keyframe that proposed it: pending, and the robot sent to validate.
  // closures.csv: closure_id,query_node,matched_node,state,true_distance_m,false,...
  std::string revoked_id;
  for (const CsvRow& c : ReadCsv(dir_ / "exp1" / "closures.csv")) {
    ASSERT_GE(c.size(), 6u);
    if (c[3] != "revoked") continue;
    revoked_id = c[0];
    EXPECT_EQ(c[5], "true") << "the revoked closure is a false one";
    EXPECT_GT(std::stod(c[4]), 1.2);
  }
  ASSERT_FALSE(revoked_id.empty());
  // steps.csv: seq,distance_m,node,mode,target_node,heading,validation_node,
  //            loop_outcome,closure_id,revocation,...
  int pending_seq = -1, revoked_seq = -1;
  for (const CsvRow& step : ReadCsv(dir_ / "exp1" / "steps.csv")) {
    ASSERT_GE(step.size(), 10u);
    if (step[8] == revoked_id && step[7] == "LOOP_OUTCOME_CLOSURE_PENDING") {
      pending_seq = std::stoi(step[0]);
      EXPECT_EQ(step[3], "NAVIGATION_MODE_ACTIVE_VALIDATION");
      EXPECT_FALSE(step[6].empty()) << "no validation node";
    }
    if (step[9] == "1") revoked_seq = std::stoi(step[0]);
  }
  EXPECT_EQ(pending_seq, 22);
  EXPECT_GT(revoked_seq, pending_seq);
  EXPECT_LE(revoked_seq, pending_seq + 3);

  // Traceable: the server says revoked, and why.
  const CommandResult shown = Run({"closure", "show", "--map", "exp1", revoked_id, "--json"});
  ASSERT_TRUE(shown.status.success()) << shown.err;
  const nlohmann::json c = nlohmann::json::parse(shown.out, nullptr, false);
  ASSERT_TRUE(c.is_object()) << shown.out;
  EXPECT_EQ(c["closure"].value("state", ""), "revoked");
  EXPECT_EQ(c["closure"].value("reason", "").rfind("invalidated: ", 0), 0u) << c["closure"].dump();
  // The restoration left an abandoned version behind for audit.
  const CommandResult versions = Run({"versions", "--map", "exp1", "--json"});
  ASSERT_TRUE(versions.status.success()) << versions.err;
  EXPECT_NE(versions.out.find("abandoned"), std::string::npos) << versions.out.substr(0, 2000);
}

TEST_F(PaperExperimentsTest, Experiment2ManyValidClosuresNoRestoration) {
  const nlohmann::json s = Sim("exp2", 20, 150);
  ASSERT_TRUE(s.is_object());
  EXPECT_EQ(s.value("keyframes", 0), 150);
  EXPECT_GE(s.value("closures_accepted", 0), 60) << s.dump();
  EXPECT_EQ(s.value("closures_revoked", -1), 0) << s.dump();
  EXPECT_EQ(s.value("restorations", -1), 0) << s.dump();
  EXPECT_EQ(s.value("false_closures_proposed", -1), 0) << s.dump();
  // Pending closures were validated along the way, not restored.
  EXPECT_GE(s.value("validation_keyframes", 0), 1) << s.dump();
  EXPECT_LT(s.value("map_rmse_m", 1e9), s.value("odometry_rmse_m", 0.0)) << s.dump();
  EXPECT_GE(s.value("stretches_under_dmax", 0.0), 0.9) << s.dump();
}

}  // namespace
}  // namespace loopmap
