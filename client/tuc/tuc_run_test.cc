#include "client/tuc/tuc_run.h"

#include <filesystem>
#include <fstream>

#include "gtest/gtest.h"
#include "tests/testing/real_data.h"

namespace loopmap {
namespace {

std::filesystem::path Write(const std::string& name, const std::string& text) {
  const auto path = std::filesystem::temp_directory_path() / name;
  std::ofstream(path) << text;
  return path;
}

TEST(TucRunTest, IntegratesVelocitiesIntoKeyframesAndAttachesCandidates) {
  std::string input;
  // 1 m/s forward for 3 s at 10 Hz.
  for (int i = 0; i <= 30; ++i) {
    input += "odom2 " + std::to_string(0.1 * i) + " 1 0 0 0.01 0.01 0.001\n";
  }
  input += "loop 2.5 0.2 0.9\n";   // Later time first, as in the real file.
  input += "loop 0.05 0.1 0.5\n";  // Both nearest keyframe 0: dropped.
  const auto path = Write("tuc_test_input.txt", input);
  auto run = ReadTucRun(path, "", {});
  ASSERT_TRUE(run.ok()) << run.status();
  // A keyframe every 0.5 m: at 0, 0.5, ..., 3.0 m.
  ASSERT_EQ(run->keyframes.size(), 7u);
  EXPECT_NEAR(run->keyframes.back().T_odom_robot.x, 3.0, 1e-9);
  EXPECT_EQ(run->candidates_read, 2);
  EXPECT_EQ(run->candidates_sent, 1);
  const TucKeyframe& with = run->keyframes[5];  // Nearest 2.5 s.
  ASSERT_EQ(with.candidates.size(), 1u);
  EXPECT_DOUBLE_EQ(with.candidates[0].matched_stamp, 0.0);
  EXPECT_DOUBLE_EQ(with.candidates[0].score, 0.9);
}

TEST(TucRunTest, BadLinesNameTheFileAndLine) {
  const auto path = Write("tuc_test_bad.txt", "odom2 0 0 0 0 1 1 1\nodom2 0.1 x\n");
  auto run = ReadTucRun(path, "", {});
  ASSERT_FALSE(run.ok());
  EXPECT_NE(run.status().message().find(":2:"), std::string::npos) << run.status();
}

TEST(TucRunTest, RealDataCorridorRunHasItsCandidates) {
  const absl::StatusOr<std::filesystem::path> input =
      testing::RealDataPath("false-loops/tuc-corridor/Corridor_Input.txt");
  ASSERT_TRUE(input.ok()) << input.status();
  auto run = ReadTucRun(*input, input->parent_path() / "Corridor_GT.txt", {});
  ASSERT_TRUE(run.ok()) << run.status();
  EXPECT_EQ(run->candidates_read, 10019);
  EXPECT_GT(run->keyframes.size(), 500u);
  EXPECT_TRUE(run->keyframes[10].ground_truth.has_value());
}

}  // namespace
}  // namespace loopmap
