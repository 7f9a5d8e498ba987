#include "core/engine/scan_codec.h"

#include <limits>

#include "gtest/gtest.h"

namespace loopmap {
namespace {

TEST(ScanCodecTest, ScanRoundTrips) {
  const StoredScan scan{-1.5, 0.01, {1.0f, 2.5f, 0.0f, std::numeric_limits<float>::infinity()}};
  absl::StatusOr<StoredScan> back = DecodeScan(EncodeScan(scan));
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->angle_min, -1.5);
  EXPECT_EQ(back->angle_increment, 0.01);
  EXPECT_EQ(back->ranges, scan.ranges);
}

TEST(ScanCodecTest, DepthRoundTripsAndCorruptBytesAreDataLoss) {
  const std::vector<float> depth = {3.25f, 0.0f, 7.5f, 12.0f};
  const std::string bytes = EncodeDepth(depth);
  absl::StatusOr<std::vector<float>> back = DecodeDepth(bytes);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(*back, depth);
  EXPECT_TRUE(DecodeDepth(EncodeDepth({})).ok());

  EXPECT_EQ(DecodeDepth(bytes.substr(0, bytes.size() - 1)).status().code(),
            absl::StatusCode::kDataLoss);
  std::string wrong_version = bytes;
  wrong_version[0] = 9;
  EXPECT_EQ(DecodeDepth(wrong_version).status().code(), absl::StatusCode::kDataLoss);
  // A scan's bytes are not a depth's.
  EXPECT_FALSE(DecodeDepth(EncodeScan({0, 0.1, {1.0f}})).ok());
}

}  // namespace
}  // namespace loopmap
