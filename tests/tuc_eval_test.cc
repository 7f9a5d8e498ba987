// The TUC corridor run (real odometry and 10,019 real appearance loop
// candidates, most of them false) streamed through a real loopmapd as
// robot-proposed loops: how many false closures the server accepts, and the
// trajectory error against ground truth.
#include <cstdio>
#include <regex>

#include "gtest/gtest.h"
#include "tests/testing/cli_runner.h"
#include "tests/testing/loopmapd_process.h"
#include "tests/testing/real_data.h"
#include "tests/testing/temp_dir.h"

namespace loopmap::testing {
namespace {

struct ReplayNumbers {
  double odometry_rmse = -1, map_rmse = -1;
  int closures = -1, false_closures = -1;
};

ReplayNumbers Parse(const std::string& out) {
  ReplayNumbers numbers;
  std::smatch m;
  if (std::regex_search(out, m, std::regex(R"(odometry RMSE ([0-9.]+) m.*map RMSE ([0-9.]+) m)"))) {
    numbers.odometry_rmse = std::stod(m[1]);
    numbers.map_rmse = std::stod(m[2]);
  }
  if (std::regex_search(
          out, m,
          std::regex(R"(ground truth: ([0-9]+), false \(> 2 m apart in truth\): ([0-9]+))"))) {
    numbers.closures = std::stoi(m[1]);
    numbers.false_closures = std::stoi(m[2]);
  }
  return numbers;
}

TEST(TucEvalTest, CorridorRunThroughTheServerCorrectsOdometry) {
  const absl::StatusOr<std::filesystem::path> input =
      RealDataPath("false-loops/tuc-corridor/Corridor_Input.txt");
  ASSERT_TRUE(input.ok()) << input.status();
  const std::filesystem::path dir = input->parent_path();
  TempDir temp("loopmap-tuc");
  LoopmapdOptions options;
  options.db = temp / "map.db";
  auto server = LoopmapdProcess::Start(options);
  ASSERT_TRUE(server.ok()) << server.status();
  for (const std::string score : {"0", "0.5", "0.8"}) {
    const std::string map = "tuc" + score;
    auto created = RunLoopmap((*server)->address(), {"map", "create", map}, temp.path());
    ASSERT_TRUE(created.ok() && created->status.success());
    auto replay = RunLoopmap(
        (*server)->address(),
        {"replay", "--map", map, "--format", "tuc", "--quiet", "--min-score", score,
         (dir / "Corridor_Input.txt").string(), "--gt", (dir / "Corridor_GT.txt").string()},
        temp.path(), std::chrono::minutes(10));
    ASSERT_TRUE(replay.ok()) << replay.status();
    ASSERT_TRUE(replay->status.success()) << replay->err;
    const ReplayNumbers numbers = Parse(replay->out);
    std::printf(
        "TUC corridor, min score %s: %d closures accepted, %d false; trajectory RMSE "
        "odometry %.2f m, map %.2f m\n",
        score.c_str(), numbers.closures, numbers.false_closures, numbers.odometry_rmse,
        numbers.map_rmse);
    ASSERT_GE(numbers.map_rmse, 0) << replay->out;
    EXPECT_LT(numbers.map_rmse, 0.1 * numbers.odometry_rmse);
    // Every candidate goes through the chi-square gate; at the 0.8 score the
    // dataset's own candidates are 13 of 139 false, and none may get through.
    if (score == "0.8") {
      EXPECT_EQ(numbers.false_closures, 0);
    }
  }
}

}  // namespace
}  // namespace loopmap::testing
