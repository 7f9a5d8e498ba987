#include "client/keyframe_log.h"

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <ostream>
#include <string>

#include "absl/strings/str_cat.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace loopmap {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// A fresh directory per test, so tests can run in parallel under ctest.
fs::path FreshDir() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  fs::path dir = fs::path(::testing::TempDir()) /
                 absl::StrCat("keyframe_log_test_", info->name(), "_", ::getpid());
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void WriteText(const fs::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

std::string Header() { return std::string(kKeyframeLogHeader) + "\n"; }

std::vector<KeyframeLogRow> SampleRows() {
  KeyframeLogRow a;
  a.seq = 0;
  a.stamp = 1700000000.125;
  a.odom = {0.1, -0.2, 0.3};
  a.image_path = "images/000000.png";
  a.depth_path = "depth/000000.txt";
  a.ground_truth = Pose2{1.0 / 3.0, 2e-17, -std::numbers::pi / 7};
  KeyframeLogRow b;
  b.seq = 5;
  b.stamp = 1700000001.5;
  b.odom = {12.345678901234567, 1e-300, std::numbers::pi};
  b.scan_path = "scan/000005.txt";
  return {a, b};
}

TEST(KeyframeLogTest, RoundTripsRowsExactly) {
  const fs::path dir = FreshDir();
  const std::vector<KeyframeLogRow> rows = SampleRows();
  ASSERT_TRUE(WriteKeyframeLog(dir, rows).ok());
  absl::StatusOr<std::vector<KeyframeLogRow>> read = ReadKeyframeLog(dir);
  ASSERT_TRUE(read.ok()) << read.status();
  EXPECT_EQ(*read, rows);
}

TEST(KeyframeLogTest, WriteCreatesDirectoryAndEmptyLogReadsBack) {
  const fs::path dir = FreshDir() / "nested" / "log";
  ASSERT_TRUE(WriteKeyframeLog(dir, {}).ok());
  absl::StatusOr<std::vector<KeyframeLogRow>> read = ReadKeyframeLog(dir);
  ASSERT_TRUE(read.ok()) << read.status();
  EXPECT_TRUE(read->empty());
}

TEST(KeyframeLogTest, ToleratesCrlfAndBlankLinesAndWrapsTheta) {
  const fs::path dir = FreshDir();
  WriteText(dir / kKeyframeLogFileName,
            std::string(kKeyframeLogHeader) +
                "\r\n1,0.5,1,2,7,,,,,,\r\n\r\n2,+1,1,2,0,a.png,,,3,4,-7\r\n");
  absl::StatusOr<std::vector<KeyframeLogRow>> read = ReadKeyframeLog(dir);
  ASSERT_TRUE(read.ok()) << read.status();
  ASSERT_EQ(read->size(), 2u);
  EXPECT_NEAR((*read)[0].odom.theta, 7 - 2 * std::numbers::pi, 1e-12);
  EXPECT_FALSE((*read)[0].ground_truth.has_value());
  ASSERT_TRUE((*read)[1].ground_truth.has_value());
  EXPECT_NEAR((*read)[1].ground_truth->theta, -7 + 2 * std::numbers::pi, 1e-12);
  EXPECT_EQ((*read)[1].image_path, "a.png");
}

TEST(KeyframeLogTest, MissingFileIsNotFound) {
  absl::StatusOr<std::vector<KeyframeLogRow>> read = ReadKeyframeLog(FreshDir());
  EXPECT_EQ(read.status().code(), absl::StatusCode::kNotFound);
  EXPECT_THAT(read.status().message(), HasSubstr("keyframes.csv"));
}

struct MalformedCase {
  std::string name;
  std::string text;
  std::string expected;  // Substring of the error message.
  friend void PrintTo(const MalformedCase& c, std::ostream* os) { *os << c.name; }
};

class MalformedLogTest : public ::testing::TestWithParam<MalformedCase> {};

TEST_P(MalformedLogTest, IsInvalidArgumentNamingLineAndField) {
  const fs::path dir = FreshDir();
  WriteText(dir / kKeyframeLogFileName, GetParam().text);
  absl::StatusOr<std::vector<KeyframeLogRow>> read = ReadKeyframeLog(dir);
  ASSERT_FALSE(read.ok());
  EXPECT_EQ(read.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(read.status().message(), HasSubstr("keyframes.csv:"));
  EXPECT_THAT(read.status().message(), HasSubstr(GetParam().expected));
}

const std::string kGood = "0,0,0,0,0,,,,,,\n";

INSTANTIATE_TEST_SUITE_P(
    AllCases, MalformedLogTest,
    ::testing::Values(
        MalformedCase{"EmptyFile", "", ":1: header"},
        MalformedCase{"WrongHeader", "seq,stamp,x,y,theta\n", ":1: header"},
        MalformedCase{"HeaderWithExtraSpace",
                      "seq, stamp,odom_x,odom_y,odom_theta,image,depth,"
                      "scan,gt_x,gt_y,gt_theta\n",
                      ":1: header"},
        MalformedCase{"TooFewFields", Header() + kGood + "1,0,0,0,0,,,,,\n",
                      ":3: expected 11 fields, found 10"},
        MalformedCase{"TooManyFields", Header() + "1,0,0,0,0,,,,,,,\n",
                      ":2: expected 11 fields, found 12"},
        MalformedCase{"BadSeq", Header() + "x1,0,0,0,0,,,,,,\n", ":2: field 1 (seq)"},
        MalformedCase{"FractionalSeq", Header() + "1.5,0,0,0,0,,,,,,\n", ":2: field 1 (seq)"},
        MalformedCase{"EmptyStamp", Header() + "1,,0,0,0,,,,,,\n", ":2: field 2 (stamp)"},
        MalformedCase{"BadOdomX", Header() + "1,0,abc,0,0,,,,,,\n", ":2: field 3 (odom_x)"},
        MalformedCase{"TrailingJunk", Header() + "1,0,0,1.5m,0,,,,,,\n", ":2: field 4 (odom_y)"},
        MalformedCase{"NanTheta", Header() + "1,0,0,0,nan,,,,,,\n", ":2: field 5 (odom_theta)"},
        MalformedCase{"InfStamp", Header() + "1,inf,0,0,0,,,,,,\n", ":2: field 2 (stamp)"},
        MalformedCase{"LeadingSpace", Header() + "1,0, 1,0,0,,,,,,\n", ":2: field 3 (odom_x)"},
        MalformedCase{"AbsoluteImage", Header() + "1,0,0,0,0,/tmp/a.png,,,,,\n",
                      ":2: field 6 (image)"},
        MalformedCase{"PartialGroundTruth", Header() + "1,0,0,0,0,,,,1,,0\n",
                      ":2: field 10 (gt_y)"},
        MalformedCase{"NanGroundTruth", Header() + "1,0,0,0,0,,,,1,NaN,0\n", ":2: field 10 (gt_y)"},
        MalformedCase{"BadGroundTruthTheta", Header() + "1,0,0,0,0,,,,1,2,x\n",
                      ":2: field 11 (gt_theta)"},
        MalformedCase{"RepeatedSeq", Header() + kGood + kGood, ":3: field 1 (seq)"},
        MalformedCase{"DecreasingSeq", Header() + "5,0,0,0,0,,,,,,\n" + kGood,
                      ":3: field 1 (seq)"}),
    [](const ::testing::TestParamInfo<MalformedCase>& info) { return info.param.name; });

TEST(KeyframeLogTest, WriteRejectsWhatReadWouldReject) {
  const fs::path dir = FreshDir();
  std::vector<KeyframeLogRow> rows = SampleRows();
  rows[1].image_path = "a,b.png";
  EXPECT_THAT(WriteKeyframeLog(dir, rows).message(), HasSubstr(":3: field 6 (image)"));

  rows = SampleRows();
  rows[0].odom.y = std::nan("");
  EXPECT_THAT(WriteKeyframeLog(dir, rows).message(), HasSubstr(":2: field 4 (odom_y)"));

  rows = SampleRows();
  rows[1].seq = rows[0].seq;
  EXPECT_THAT(WriteKeyframeLog(dir, rows).message(), HasSubstr(":3: field 1 (seq)"));

  rows = SampleRows();
  rows[0].ground_truth->theta = INFINITY;
  EXPECT_EQ(WriteKeyframeLog(dir, rows).code(), absl::StatusCode::kInvalidArgument);
  EXPECT_FALSE(fs::exists(dir / kKeyframeLogFileName));
}

TEST(DepthFileTest, RoundTripsExactly) {
  const fs::path path = FreshDir() / "depth.txt";
  const std::vector<float> depth = {1.5f, 0.0f, -1.0f, 3.14159274f, 1e-7f, 123.456f};
  ASSERT_TRUE(WriteDepthFile(path, depth).ok());
  absl::StatusOr<std::vector<float>> read = ReadDepthFile(path);
  ASSERT_TRUE(read.ok()) << read.status();
  EXPECT_EQ(*read, depth);
}

TEST(DepthFileTest, MalformedFilesNameTheValue) {
  const fs::path dir = FreshDir();
  WriteText(dir / "bad.txt", "1 2 x 4\n");
  EXPECT_THAT(ReadDepthFile(dir / "bad.txt").status().message(), HasSubstr(":1: value 3"));
  WriteText(dir / "nan.txt", "1 nan\n");
  EXPECT_THAT(ReadDepthFile(dir / "nan.txt").status().message(), HasSubstr(":1: value 2"));
  WriteText(dir / "two.txt", "1 2\n3 4\n");
  EXPECT_THAT(ReadDepthFile(dir / "two.txt").status().message(), HasSubstr("exactly one line"));
  WriteText(dir / "empty.txt", "\n");
  EXPECT_EQ(ReadDepthFile(dir / "empty.txt").status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ReadDepthFile(dir / "missing.txt").status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(WriteDepthFile(dir / "w.txt", {1.0f, NAN}).code(), absl::StatusCode::kInvalidArgument);
}

TEST(ScanFileTest, RoundTripsExactly) {
  const fs::path path = FreshDir() / "scan.txt";
  LaserScan scan{-std::numbers::pi / 2, std::numbers::pi / 180, {1.0f, 2.5f, 0.0f, 30.125f}};
  ASSERT_TRUE(WriteScanFile(path, scan).ok());
  absl::StatusOr<LaserScan> read = ReadScanFile(path);
  ASSERT_TRUE(read.ok()) << read.status();
  EXPECT_EQ(*read, scan);
}

TEST(ScanFileTest, MalformedFilesAreRejected) {
  const fs::path dir = FreshDir();
  WriteText(dir / "short.txt", "0.5\n");
  EXPECT_THAT(ReadScanFile(dir / "short.txt").status().message(), HasSubstr("angle_min"));
  WriteText(dir / "zero.txt", "0 0 1 2\n");
  EXPECT_THAT(ReadScanFile(dir / "zero.txt").status().message(),
              HasSubstr("value 2 (angle_increment)"));
  WriteText(dir / "bad.txt", "0 0.1 1 z\n");
  EXPECT_THAT(ReadScanFile(dir / "bad.txt").status().message(), HasSubstr(":1: value 4"));
  EXPECT_EQ(WriteScanFile(dir / "w.txt", LaserScan{0.0, 0.0, {1.0f}}).code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace loopmap
