// `loopmap sim` end to end: the closed-loop simulated robot against a real
// loopmapd on a loopback port, on world "loop" (no aliasing), seed 1, 40
// keyframes. Checks the JSON summary and the files it writes.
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
#include "opencv2/core.hpp"
#include "opencv2/imgcodecs.hpp"
#include "tests/testing/child_process.h"
#include "tests/testing/cli_runner.h"
#include "tests/testing/loopmapd_process.h"
#include "tests/testing/server_test.h"

namespace loopmap {
namespace {

using ::loopmap::testing::CommandResult;
using ::loopmap::testing::LoopmapdProcess;

constexpr int kSteps = 40;

std::string Describe(const CommandResult& r) {
  return absl::StrCat(r.status.ToString(), "\n--- stdout:\n", r.out.substr(0, 2000),
                      "\n--- stderr:\n", r.err.substr(0, 2000));
}

int CountLines(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::string line;
  int lines = 0;
  while (std::getline(in, line)) lines += !line.empty();
  return lines;
}

class SimTest : public testing::ServerTest {
 protected:
  SimTest() : ServerTest("loopmap-sim") {}
  CommandResult Sim(const std::vector<std::string>& args) { return Run(args); }
};

TEST_F(SimTest, ClosedLoopRunOnWorldLoopClosesLoopsAndBeatsOdometry) {
  const std::filesystem::path out = dir_ / "run";
  const CommandResult r = Sim({"sim", "--map", "lab", "--world", "loop", "--seed", "1", "--steps",
                               absl::StrCat(kSteps), "--out", out.string()});
  ASSERT_TRUE(r.status.success()) << Describe(r);
  // Progress on stderr, one line per 10 steps.
  EXPECT_NE(r.err.find("step 10/40"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("step 40/40"), std::string::npos) << r.err;

  const std::vector<std::string> lines = absl::StrSplit(r.out, '\n', absl::SkipEmpty());
  ASSERT_FALSE(lines.empty()) << Describe(r);
  const nlohmann::json summary = nlohmann::json::parse(lines.back(), nullptr, false);
  ASSERT_TRUE(summary.is_object()) << lines.back();
  EXPECT_EQ(summary.value("keyframes", -1), kSteps);
  // At most 1 m a step: a validation detour may end a step short at the
  // node the robot was sent to look from.
  EXPECT_LE(summary.value("distance_m", 0.0), kSteps - 1 + 1e-6);
  EXPECT_GT(summary.value("distance_m", 0.0), 0.9 * (kSteps - 1));
  EXPECT_GE(summary.value("closures_accepted", 0), 1) << summary.dump();
  EXPECT_EQ(summary.value("false_closures_left", -1), 0) << summary.dump();
  const double odometry_rmse = summary.value("odometry_rmse_m", 0.0);
  const double map_rmse = summary.value("map_rmse_m", 1e9);
  EXPECT_GT(odometry_rmse, 0.0) << summary.dump();
  EXPECT_LT(map_rmse, odometry_rmse) << summary.dump();
  EXPECT_LE(summary.value("max_stretch_m", 1e9), kSteps) << summary.dump();
  EXPECT_EQ(summary.value("restorations", -1), 0) << summary.dump();

  EXPECT_EQ(CountLines(out / "truth.csv"), kSteps + 1);
  EXPECT_EQ(CountLines(out / "estimate.csv"), kSteps + 1);
  EXPECT_EQ(CountLines(out / "steps.csv"), kSteps + 1);
  EXPECT_GE(CountLines(out / "closures.csv"), 1 + summary.value("closures_accepted", 0));
  const cv::Mat png = cv::imread((out / "run.png").string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(png.empty()) << "run.png does not decode";
  EXPECT_GT(png.cols, 300);
  EXPECT_GT(png.rows, 200);
}

TEST_F(SimTest, RefusesAMapThatAlreadyHasNodes) {
  ASSERT_TRUE(
      Sim({"sim", "--map", "lab", "--steps", "3", "--quiet", "--out", (dir_ / "first").string()})
          .status.success());
  const CommandResult again =
      Sim({"sim", "--map", "lab", "--steps", "3", "--out", (dir_ / "second").string()});
  EXPECT_EQ(again.status.code, 1) << Describe(again);
  EXPECT_NE(again.err.find("already has 3 nodes"), std::string::npos) << again.err;
}

TEST_F(SimTest, ServerDeathMidRunEndsTheRunWithAnErrorNamingTheKeyframe) {
  absl::StatusOr<std::unique_ptr<testing::ChildProcess>> sim = testing::ChildProcess::Spawn(
      {testing::BinaryPath("loopmap").string(), "--server", server_->address(), "sim", "--map",
       "doomed", "--steps", "100000", "--out", (dir_ / "doomed").string()},
      dir_ / "doomed.stdout", dir_ / "doomed.stderr");
  ASSERT_TRUE(sim.ok()) << sim.status();
  absl::StatusOr<std::string> progress = (*sim)->WaitForOutput(
      testing::ChildProcess::Stream::kStderr,
      [](const std::string& err) { return err.find("step 10/") != std::string::npos; },
      std::chrono::seconds(120));
  ASSERT_TRUE(progress.ok()) << progress.status();
  ASSERT_TRUE(server_->Kill().ok());
  // The robot waits for an ack that never comes; the probe notices within
  // about a second.
  absl::StatusOr<testing::ExitStatus> exit = (*sim)->Wait(std::chrono::seconds(30));
  ASSERT_TRUE(exit.ok()) << exit.status();
  EXPECT_EQ(exit->code, 1) << exit->ToString();
  const std::string err = (*sim)->ReadStderr();
  EXPECT_NE(err.find("keyframe seq"), std::string::npos) << err;
  EXPECT_EQ((*sim)->ReadStdout(), "");  // No summary for a run that did not finish.
}

TEST_F(SimTest, UnknownWorldAndMissingMapAreUsageErrors) {
  const CommandResult no_map = Sim({"sim", "--steps", "3"});
  EXPECT_EQ(no_map.status.code, 2) << Describe(no_map);
  const CommandResult bad_world = Sim({"sim", "--map", "x", "--world", "nowhere"});
  EXPECT_EQ(bad_world.status.code, 1) << Describe(bad_world);
  EXPECT_NE(bad_world.err.find("no simulator world named \"nowhere\""), std::string::npos)
      << bad_world.err;
}

}  // namespace
}  // namespace loopmap
