// `loopmap optimize --robust`: an offline g2o file with false loops, each loop
// decided before the solve (outlier_rejection.h), through the real CLI, and
// its picture.
#include <cmath>
#include <set>
#include <string>
#include <utility>

#include "absl/strings/str_format.h"
#include "gtest/gtest.h"
#include "nlohmann/json.hpp"
#include "opencv2/core.hpp"
#include "opencv2/imgcodecs.hpp"
#include "tests/testing/server_test.h"

namespace loopmap {
namespace {

using ::loopmap::testing::CommandResult;

class OptimizeTest : public testing::ServerTest {
 protected:
  OptimizeTest() : ServerTest("loopmap-optimize") {}
};

// Two laps of a 10 x 10 m square (1 m steps), every second-lap node tied to
// its first-lap twin, and three false loops claiming far places are the same.
std::string TwoLapsWithFalseLoops() {
  std::string g2o;
  for (int i = 0; i < 80; ++i) {
    const double turn = (i + 1) % 10 == 0 ? M_PI / 2 : 0.0;
    absl::StrAppendFormat(&g2o, "EDGE_SE2 %d %d 1 0 %.17g 100 0 0 100 0 1000\n", i, i + 1, turn);
  }
  for (int i = 41; i <= 80; ++i) {
    absl::StrAppendFormat(&g2o, "EDGE_SE2 %d %d 0 0 0 100 0 0 100 0 1000\n", i - 40, i);
  }
  for (const auto& [from, to] : {std::pair{5, 65}, {12, 77}, {33, 52}}) {
    absl::StrAppendFormat(&g2o, "EDGE_SE2 %d %d 0 0 0 100 0 0 100 0 1000\n", from, to);
  }
  return g2o;
}

TEST_F(OptimizeTest, RobustRejectsTheFalseLoopsAndKeepsTheTrueOnes) {
  const std::string path = WriteFile("false.g2o", TwoLapsWithFalseLoops());
  const CommandResult r = Run({"optimize", "--robust", "--json", path});
  ASSERT_TRUE(r.status.success()) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out, nullptr, false);
  ASSERT_TRUE(j.is_object()) << r.out;
  EXPECT_EQ(j.value("loops", 0), 43);
  EXPECT_EQ(j.value("kept", 0), 40);
  ASSERT_EQ(j["rejected_loops"].size(), 3u) << j.dump(2);
  std::set<std::pair<int, int>> rejected;
  for (const nlohmann::json& loop : j["rejected_loops"]) {
    rejected.insert({loop.value("from", -1), loop.value("to", -1)});
    EXPECT_FALSE(loop.value("reason", "").empty()) << loop.dump();
  }
  EXPECT_EQ(rejected, (std::set<std::pair<int, int>>{{5, 65}, {12, 77}, {33, 52}}));
  // The kept graph is consistent; the plain solve of the whole file is not.
  EXPECT_LT(j.value("final_chi2", 1e9), 1e-6);
  const CommandResult plain = Run({"optimize", "--json", path});
  ASSERT_TRUE(plain.status.success()) << plain.err;
  const nlohmann::json p = nlohmann::json::parse(plain.out, nullptr, false);
  EXPECT_GT(p.value("final_chi2", 0.0), 100.0) << plain.out;

  const CommandResult text = Run({"optimize", "--robust", path});
  ASSERT_TRUE(text.status.success()) << text.err;
  EXPECT_NE(text.out.find("robust: 40 loops kept, 3 rejected"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("rejected 5 -> 65: "), std::string::npos) << text.out;
  // The picture: the rejected loops are drawn in the rejected colour (red).
  const std::string png = (dir_ / "robust.png").string();
  ASSERT_TRUE(Run({"optimize", "--robust", "--picture", png, path}).status.success());
  const cv::Mat image = cv::imread(png, cv::IMREAD_COLOR);
  ASSERT_FALSE(image.empty()) << "OpenCV cannot decode " << png;
  cv::Mat red;
  cv::inRange(image, cv::Scalar(30, 30, 200), cv::Scalar(50, 50, 240), red);
  EXPECT_GT(cv::countNonZero(red), 500);
  // The plain solve keeps every loop: nothing red above the legend (whose
  // swatch for "rejected" is red).
  const std::string plain_png = (dir_ / "plain.png").string();
  ASSERT_TRUE(Run({"optimize", "--picture", plain_png, path}).status.success());
  const cv::Mat plain_image = cv::imread(plain_png, cv::IMREAD_COLOR);
  ASSERT_FALSE(plain_image.empty()) << "OpenCV cannot decode " << plain_png;
  cv::inRange(plain_image.rowRange(0, plain_image.rows * 9 / 10), cv::Scalar(30, 30, 200),
              cv::Scalar(50, 50, 240), red);
  EXPECT_EQ(cv::countNonZero(red), 0);

  const CommandResult init = Run({"optimize", "--robust", "--init", "tree", path});
  EXPECT_EQ(init.status.code, 2);
  EXPECT_NE(init.err.find("--init does not apply with --robust"), std::string::npos) << init.err;
  const CommandResult solver = Run({"optimize", "--robust", "--solver", "ceres", path});
  EXPECT_EQ(solver.status.code, 2);
  EXPECT_NE(solver.err.find("--solver does not apply with --robust"), std::string::npos)
      << solver.err;
}

// -o writes the solution as g2o: every vertex at its optimised pose and only
// the edges the solve kept, so reading it back starts at the optimum.
TEST_F(OptimizeTest, OutputFileHoldsTheSolutionAndOnlyTheKeptLoops) {
  const std::string text = TwoLapsWithFalseLoops();
  const std::string path = WriteFile("false.g2o", text);
  const std::string solution = (dir_ / "solution.g2o").string();
  const CommandResult r = Run({"optimize", "--robust", "-o", solution, path});
  ASSERT_TRUE(r.status.success()) << r.err;
  EXPECT_NE(r.out.find("solution written to " + solution), std::string::npos) << r.out;
  const CommandResult again = Run({"optimize", "--json", "--init", "file", solution});
  ASSERT_TRUE(again.status.success()) << again.err;
  const nlohmann::json j = nlohmann::json::parse(again.out, nullptr, false);
  ASSERT_TRUE(j.is_object()) << again.out;
  EXPECT_EQ(j.value("nodes", 0), 81);
  EXPECT_EQ(j.value("edges", 0), 80 + 40);  // Odometry and the 40 true loops.
  EXPECT_LT(j.value("initial_chi2", 1e9), 1e-6) << again.out;
  EXPECT_EQ(j.value("iterations", -1), 0) << again.out;
  EXPECT_EQ(testing::ReadFileOrEmpty(path), text) << "the input file must not change";

  // The plain solve keeps every edge; both backends give the same file.
  const std::string gn = (dir_ / "gn.g2o").string(), ceres = (dir_ / "ceres.g2o").string();
  ASSERT_TRUE(Run({"optimize", "-o", gn, path}).status.success());
  ASSERT_TRUE(Run({"optimize", "--solver", "ceres", "-o", ceres, path}).status.success());
  const CommandResult gn_read = Run({"optimize", "--json", "--init", "file", gn});
  ASSERT_TRUE(gn_read.status.success()) << gn_read.err;
  EXPECT_EQ(nlohmann::json::parse(gn_read.out).value("edges", 0), 80 + 43);
  const CommandResult ceres_read = Run({"optimize", "--json", "--init", "file", ceres});
  ASSERT_TRUE(ceres_read.status.success()) << ceres_read.err;
  EXPECT_NEAR(nlohmann::json::parse(gn_read.out).value("initial_chi2", -1.0),
              nlohmann::json::parse(ceres_read.out).value("initial_chi2", -2.0), 1e-9);

  const CommandResult self = Run({"optimize", "-o", path, path});
  EXPECT_NE(self.status.code, 0);
  EXPECT_NE(self.err.find("is the input file"), std::string::npos) << self.err;
  EXPECT_EQ(testing::ReadFileOrEmpty(path), text);
}

}  // namespace
}  // namespace loopmap
