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
  ASSERT_TRUE(Run({"optimize", "--robust", "--out", png, path}).status.success());
  const cv::Mat image = cv::imread(png, cv::IMREAD_COLOR);
  ASSERT_FALSE(image.empty()) << "OpenCV cannot decode " << png;
  cv::Mat red;
  cv::inRange(image, cv::Scalar(30, 30, 200), cv::Scalar(50, 50, 240), red);
  EXPECT_GT(cv::countNonZero(red), 500);
  EXPECT_EQ(Run({"optimize", "--out", png, path}).status.code, 2);  // --out needs --robust.

  const CommandResult init = Run({"optimize", "--robust", "--init", "tree", path});
  EXPECT_EQ(init.status.code, 2);
  EXPECT_NE(init.err.find("--init does not apply with --robust"), std::string::npos) << init.err;
}

}  // namespace
}  // namespace loopmap
