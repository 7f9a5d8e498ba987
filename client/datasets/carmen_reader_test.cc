#include "client/datasets/carmen_reader.h"

#include <zlib.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <set>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "client/datasets/keyframe_selector.h"
#include "gtest/gtest.h"
#include "tests/testing/real_data.h"

namespace loopmap {
namespace {

// Two ODOM messages bracket the first scan; the ODOM stamps are out of order,
// as in the real logs. The second scan has a max-range marker (81.83).
constexpr char kLog[] =
    "# message formats defined: PARAM SYNC ODOM FLASER\n"
    "PARAM robot_frontlaser_offset 0.0 nohost 0\n"
    "ODOM 2 0 0.2 0 0 0 2.0 pippo 2.0\n"
    "ODOM 0 0 0 0 0 0 1.0 pippo 1.0\n"
    "FLASER 4 1.0 2.0 3.0 4.0 10 20 0.5 10 20 0.5 1.5 pippo 1.5\n"
    "NEFF 15\n"
    "\n"
    "FLASER 4 1.0 81.83 0 -1 11 21 -3.2 11 21 -3.2 5.0 pippo 5.0\n";

TEST(CarmenReaderTest, ParsesScansWithCorrectedPoseAndInterpolatedOdometry) {
  absl::StatusOr<CarmenLog> log = ParseCarmenLog(kLog, "inline.log");
  ASSERT_TRUE(log.ok()) << log.status();
  ASSERT_EQ(log->scans.size(), 2u);
  EXPECT_EQ(log->odom_messages, 2);
  const CarmenScan& a = log->scans[0];
  EXPECT_EQ(a.line, 5);
  EXPECT_DOUBLE_EQ(a.stamp, 1.5);
  EXPECT_DOUBLE_EQ(a.scan.angle_min, -std::numbers::pi / 2);
  EXPECT_DOUBLE_EQ(a.scan.angle_increment, std::numbers::pi / 4);
  EXPECT_EQ(a.scan.ranges, (std::vector<float>{1.f, 2.f, 3.f, 4.f}));
  EXPECT_EQ(a.T_world_robot, (Pose2{10, 20, 0.5}));
  EXPECT_NEAR(a.T_odom_robot.x, 1.0, 1e-12);
  EXPECT_NEAR(a.T_odom_robot.theta, 0.1, 1e-12);
  // After the last ODOM: the nearest (last) pose.
  EXPECT_NEAR(log->scans[1].T_odom_robot.x, 2.0, 1e-12);
  EXPECT_NEAR(log->scans[1].T_world_robot.theta, WrapAngle(-3.2), 1e-12);
}

TEST(CarmenReaderTest, MaxRangeAndNonPositiveReadingsBecomeNoReturn) {
  absl::StatusOr<CarmenLog> log = ParseCarmenLog(kLog, "inline.log");
  ASSERT_TRUE(log.ok()) << log.status();
  EXPECT_EQ(log->scans[1].scan.ranges, (std::vector<float>{1.f, 0.f, 0.f, 0.f}));
}

TEST(CarmenReaderTest, OddBeamCountsKeepOneDegreeSteps) {
  std::string line = "ODOM 0 0 0 0 0 0 1.0 h 1.0\nFLASER 181";
  for (int i = 0; i < 181; ++i) line += " 1";
  line += " 0 0 0 0 0 0 1.0 h 1.0\n";
  absl::StatusOr<CarmenLog> log = ParseCarmenLog(line, "odd.log");
  ASSERT_TRUE(log.ok()) << log.status();
  EXPECT_NEAR(log->scans[0].scan.angle_increment, std::numbers::pi / 180, 1e-15);
}

TEST(CarmenReaderTest, ShortFlaserNamesFileAndLine) {
  absl::StatusOr<CarmenLog> log =
      ParseCarmenLog("ODOM 0 0 0 0 0 0 1 h 1\n\nFLASER 5 1 2 3 0 0 0\n", "bad.log");
  ASSERT_FALSE(log.ok());
  EXPECT_EQ(log.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(log.status().message().find("bad.log:3"), std::string::npos) << log.status();
}

TEST(CarmenReaderTest, NonNumericOdomFieldNamesTheField) {
  absl::StatusOr<CarmenLog> log = ParseCarmenLog("ODOM 0 zz 0 0 0 0 1 h 1\n", "bad.log");
  ASSERT_FALSE(log.ok());
  EXPECT_NE(log.status().message().find("bad.log:1: ODOM y 'zz'"), std::string::npos)
      << log.status();
}

TEST(CarmenReaderTest, LogWithoutOdometryIsRejected) {
  absl::StatusOr<CarmenLog> log = ParseCarmenLog("FLASER 2 1 1 0 0 0 0 0 0 1 h 1\n", "noodom.log");
  EXPECT_EQ(log.status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(CarmenReaderTest, MissingFileIsNotFound) {
  EXPECT_EQ(ReadCarmenLog("/nonexistent/x.log.gz").status().code(), absl::StatusCode::kNotFound);
}

TEST(CarmenReaderTest, ReadsPlainTextFiles) {
  const std::filesystem::path path =
      std::filesystem::path(::testing::TempDir()) / "carmen_reader_plain.log";
  std::ofstream(path) << kLog;
  absl::StatusOr<CarmenLog> log = ReadCarmenLog(path);
  ASSERT_TRUE(log.ok()) << log.status();
  EXPECT_EQ(log->scans.size(), 2u);
}

// Stamps written with too few digits: every message carries stamp 7, so by
// stamp every scan would get one pose. Each takes the ODOM before it instead.
TEST(CarmenReaderTest, ScansSharingAStampTakeTheOdometryBeforeThemInTheFile) {
  constexpr char kCoarse[] =
      "FLASER 4 1 1 1 1 0 0 0 0 0 0 7 h 7\n"  // Before any ODOM: the first one.
      "ODOM 1 0 0 0 0 0 7 h 7\n"
      "FLASER 4 1 1 1 1 1 0 0 1 0 0 7 h 7\n"
      "ODOM 2 0 0 0 0 0 7 h 7\n"
      "ODOM 3 0 0.3 0 0 0 7 h 7\n"
      "FLASER 4 1 1 1 1 3 0 0 3 0 0 7 h 7\n";
  absl::StatusOr<CarmenLog> log = ParseCarmenLog(kCoarse, "coarse.log");
  ASSERT_TRUE(log.ok()) << log.status();
  EXPECT_EQ(log->pairing, CarmenOdometryPairing::kLastBeforeInFile);
  EXPECT_NE(log->warning.find("lines 1 and 3 share the stamp 7"), std::string::npos)
      << log->warning;
  ASSERT_EQ(log->scans.size(), 3u);
  EXPECT_EQ(log->scans[0].T_odom_robot, (Pose2{1, 0, 0}));
  EXPECT_EQ(log->scans[1].T_odom_robot, (Pose2{1, 0, 0}));
  EXPECT_EQ(log->scans[2].T_odom_robot, (Pose2{3, 0, 0.3}));

  // Distinct scan stamps (ODOM ties and steps back are normal): by stamp.
  absl::StatusOr<CarmenLog> fine = ParseCarmenLog(kLog, "inline.log");
  ASSERT_TRUE(fine.ok()) << fine.status();
  EXPECT_EQ(fine->pairing, CarmenOdometryPairing::kInterpolatedByStamp);
  EXPECT_EQ(fine->warning, "");
}

// A public log whose stamps lost their digits, made from each dev log by
// flooring every stamp to a minute: it must stream about as many keyframes
// as the original (within 10 %), instead of the robot standing still.
TEST(CarmenReaderTest, RealDataLogsWithMinuteStampsKeepTheirKeyframes) {
  for (const char* name : {"intel", "aces", "freiburg-079"}) {
    SCOPED_TRACE(name);
    const absl::StatusOr<std::filesystem::path> path =
        testing::RealDataPath(absl::StrCat("laser/carmen/", name, "-corrected.log.gz"));
    ASSERT_TRUE(path.ok()) << path.status();
    absl::StatusOr<CarmenLog> original = ReadCarmenLog(*path);
    ASSERT_TRUE(original.ok()) << original.status();
    ASSERT_EQ(original->pairing, CarmenOdometryPairing::kInterpolatedByStamp);

    gzFile file = gzopen(path->c_str(), "rb");
    ASSERT_NE(file, nullptr);
    std::string text;
    char buffer[1 << 16];
    for (int got; (got = gzread(file, buffer, sizeof(buffer))) > 0;) text.append(buffer, got);
    gzclose(file);
    std::string coarse;
    for (absl::string_view line : absl::StrSplit(text, '\n')) {
      std::vector<std::string> tokens = absl::StrSplit(line, ' ', absl::SkipEmpty());
      std::vector<size_t> stamps;  // The timestamp and logger_timestamp fields.
      if (!tokens.empty() && tokens[0] == "ODOM" && tokens.size() >= 10) stamps = {7, 9};
      if (!tokens.empty() && tokens[0] == "FLASER" && tokens.size() > 2) {
        const size_t n = std::stoul(tokens[1]);
        if (tokens.size() >= n + 11) stamps = {n + 8, n + 10};
      }
      for (size_t i : stamps) {
        tokens[i] = absl::StrFormat("%g", 60.0 * std::floor(std::stod(tokens[i]) / 60.0));
      }
      absl::StrAppend(&coarse, absl::StrJoin(tokens, " "), "\n");
    }
    absl::StatusOr<CarmenLog> rounded = ParseCarmenLog(coarse, "rounded.log");
    ASSERT_TRUE(rounded.ok()) << rounded.status();
    EXPECT_EQ(rounded->pairing, CarmenOdometryPairing::kLastBeforeInFile);
    ASSERT_EQ(rounded->scans.size(), original->scans.size());
    // The warning counts the distinct stamps of the whole log (one a minute).
    std::set<double> distinct;
    for (const CarmenScan& scan : rounded->scans) distinct.insert(scan.stamp);
    EXPECT_GT(distinct.size(), 10u);
    EXPECT_NE(rounded->warning.find(absl::StrFormat("(%d distinct stamps for %d scans)",
                                                    distinct.size(), rounded->scans.size())),
              std::string::npos)
        << rounded->warning;

    auto keyframes = [](const CarmenLog& log) {
      std::vector<Pose2> odometry;
      for (const CarmenScan& scan : log.scans) odometry.push_back(scan.T_odom_robot);
      return SelectKeyframes(odometry).size();
    };
    const double want = static_cast<double>(keyframes(*original));
    const double got = static_cast<double>(keyframes(*rounded));
    std::printf("%s: %.0f keyframes from the log, %.0f with minute stamps\n", name, want, got);
    EXPECT_NEAR(got, want, 0.1 * want);
  }
}

TEST(CarmenReaderTest, ReadsTheRealDataIntelLog) {
  const absl::StatusOr<std::filesystem::path> path =
      testing::RealDataPath("laser/carmen/intel-corrected.log.gz");
  ASSERT_TRUE(path.ok()) << path.status();
  absl::StatusOr<CarmenLog> log = ReadCarmenLog(*path);
  ASSERT_TRUE(log.ok()) << log.status();
  ASSERT_EQ(log->scans.size(), 910u);
  EXPECT_EQ(log->odom_messages, 14541);
  for (const CarmenScan& s : log->scans) {
    ASSERT_EQ(s.scan.ranges.size(), 180u);
    // ODOM tracks the corrected pose closely in these logs (see the header).
    EXPECT_LT(Distance(s.T_odom_robot, s.T_world_robot), 1.0) << "line " << s.line;
  }
}

}  // namespace
}  // namespace loopmap
