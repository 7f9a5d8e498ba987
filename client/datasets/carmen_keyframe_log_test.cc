#include "client/datasets/carmen_keyframe_log.h"

#include <filesystem>
#include <vector>

#include "client/keyframe_log.h"
#include "gtest/gtest.h"

namespace loopmap {
namespace {

CarmenLog ThreeScans() {
  CarmenLog log;
  for (int i = 0; i < 3; ++i) {
    CarmenScan s;
    s.line = 10 + i;
    s.stamp = 1.0 + i;
    s.scan = {-1.5, 0.5, {1.f + i, 0.f, 2.5f}};
    s.T_odom_robot = {0.5 * i, 0, 0.1 * i};
    s.T_world_robot = {0.5 * i, 0.01 * i, 0.1 * i};
    log.scans.push_back(s);
  }
  return log;
}

TEST(CarmenKeyframeLogTest, WrittenLogReadsBackWithScansOdometryAndGroundTruth) {
  const std::filesystem::path dir =
      std::filesystem::path(::testing::TempDir()) / "carmen_keyframe_log_test";
  std::filesystem::remove_all(dir);
  const CarmenLog log = ThreeScans();
  ASSERT_TRUE(WriteCarmenKeyframeLog(log, {0, 2}, dir).ok());
  absl::StatusOr<std::vector<KeyframeLogRow>> rows = ReadKeyframeLog(dir);
  ASSERT_TRUE(rows.ok()) << rows.status();
  ASSERT_EQ(rows->size(), 2u);
  EXPECT_EQ((*rows)[1].seq, 1);
  EXPECT_EQ((*rows)[1].stamp, 3.0);
  EXPECT_EQ((*rows)[1].odom, log.scans[2].T_odom_robot);
  EXPECT_EQ((*rows)[1].ground_truth, log.scans[2].T_world_robot);
  absl::StatusOr<LaserScan> scan = ReadScanFile(dir / (*rows)[1].scan_path);
  ASSERT_TRUE(scan.ok()) << scan.status();
  EXPECT_EQ(*scan, log.scans[2].scan);
}

TEST(CarmenKeyframeLogTest, OutOfRangeOrUnorderedIndicesAreRejected) {
  const std::filesystem::path dir =
      std::filesystem::path(::testing::TempDir()) / "carmen_keyframe_log_bad";
  EXPECT_EQ(WriteCarmenKeyframeLog(ThreeScans(), {0, 3}, dir).code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(WriteCarmenKeyframeLog(ThreeScans(), {1, 1}, dir).code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace loopmap
