#include "core/verification/feature_codec.h"

#include <cstdio>
#include <cstring>
#include <random>
#include <string>

#include "core/verification/testing/synthetic_panorama.h"
#include "gtest/gtest.h"
#include "opencv2/core.hpp"

namespace loopmap {
namespace {

using ::loopmap::testing::SyntheticPanorama;

ImageFeatures Extract(DescriptorKind kind, uint64_t seed = 11) {
  FeatureOptions options;
  options.kind = kind;
  options.wrap_columns = true;
  absl::StatusOr<ImageFeatures> features = ExtractFeatures(SyntheticPanorama(seed), options);
  EXPECT_TRUE(features.ok()) << features.status();
  return *std::move(features);
}

void ExpectSame(const ImageFeatures& a, const ImageFeatures& b) {
  EXPECT_EQ(a.kind, b.kind);
  EXPECT_EQ(a.image_width, b.image_width);
  EXPECT_EQ(a.image_height, b.image_height);
  EXPECT_EQ(a.keypoints, b.keypoints);
  ASSERT_EQ(a.descriptors.size(), b.descriptors.size());
  ASSERT_EQ(a.descriptors.type(), b.descriptors.type());
  for (int r = 0; r < a.descriptors.rows; ++r) {
    const cv::Mat ra = a.descriptors.row(r), rb = b.descriptors.row(r);
    ASSERT_EQ(std::memcmp(ra.data, rb.data, ra.cols * ra.elemSize()), 0) << "row " << r;
  }
}

TEST(FeatureCodecTest, OrbRoundTripIsExact) {
  const ImageFeatures features = Extract(DescriptorKind::kOrb);
  ASSERT_GT(features.keypoints.size(), 100u);
  const std::string blob = EncodeFeatures(features);
  EXPECT_EQ(blob.size(), 18 + features.keypoints.size() * (13 + 32) + 4);
  std::printf("%zu ORB features encode to %zu bytes\n", features.keypoints.size(), blob.size());
  const absl::StatusOr<ImageFeatures> decoded = DecodeFeatures(blob);
  ASSERT_TRUE(decoded.ok()) << decoded.status();
  ExpectSame(features, *decoded);
  EXPECT_EQ(EncodeFeatures(*decoded), blob);
}

TEST(FeatureCodecTest, SiftRoundTripIsExact) {
  const ImageFeatures features = Extract(DescriptorKind::kSift);
  ASSERT_GT(features.keypoints.size(), 10u);
  const absl::StatusOr<ImageFeatures> decoded = DecodeFeatures(EncodeFeatures(features));
  ASSERT_TRUE(decoded.ok()) << decoded.status();
  ExpectSame(features, *decoded);
}

TEST(FeatureCodecTest, EmptyFeaturesRoundTrip) {
  ImageFeatures empty;
  empty.image_width = 320;
  empty.image_height = 64;
  empty.descriptors = cv::Mat(0, 32, CV_8U);
  const absl::StatusOr<ImageFeatures> decoded = DecodeFeatures(EncodeFeatures(empty));
  ASSERT_TRUE(decoded.ok()) << decoded.status();
  EXPECT_TRUE(decoded->keypoints.empty());
  EXPECT_EQ(decoded->descriptors.rows, 0);
  EXPECT_EQ(decoded->image_width, 320);
}

TEST(FeatureCodecTest, HeaderLayoutIsPinned) {
  ImageFeatures one;
  one.image_width = 320;
  one.image_height = 64;
  one.keypoints = {{1.5f, 2.0f, 90.0f, 1}};
  one.descriptors = cv::Mat(1, 32, CV_8U, cv::Scalar(0xAB));
  const std::string blob = EncodeFeatures(one);
  ASSERT_EQ(blob.size(), 18u + 13u + 32u + 4u);
  const std::string header(
      "\x01\x01\x00\x00"
      "\x40\x01\x00\x00"
      "\x40\x00\x00\x00"
      "\x01\x00\x00\x00"
      "\x20\x00",
      18);
  EXPECT_EQ(blob.substr(0, 18), header);
  EXPECT_EQ(blob.substr(18, 4), std::string("\x00\x00\xc0\x3f", 4));  // 1.5f little-endian.
  EXPECT_EQ(static_cast<unsigned char>(blob[18 + 12]), 1);            // Octave.
}

TEST(FeatureCodecTest, TruncatedOrExtendedInputIsDataLoss) {
  const std::string blob = EncodeFeatures(Extract(DescriptorKind::kOrb));
  for (size_t length = 0; length < blob.size(); length += (length < 64 ? 1 : 97)) {
    EXPECT_EQ(DecodeFeatures(blob.substr(0, length)).status().code(), absl::StatusCode::kDataLoss)
        << "length " << length;
  }
  EXPECT_EQ(DecodeFeatures(blob + '\0').status().code(), absl::StatusCode::kDataLoss);
}

TEST(FeatureCodecTest, FlippedBitsAreDataLoss) {
  const std::string blob = EncodeFeatures(Extract(DescriptorKind::kOrb));
  // Every byte except the version byte (a higher version is a different error).
  for (size_t i = 1; i < blob.size(); i += 13) {
    std::string corrupt = blob;
    corrupt[i] = static_cast<char>(corrupt[i] ^ 0x10);
    EXPECT_EQ(DecodeFeatures(corrupt).status().code(), absl::StatusCode::kDataLoss) << "byte " << i;
  }
  std::string zero_version = blob;
  zero_version[0] = 0;
  EXPECT_EQ(DecodeFeatures(zero_version).status().code(), absl::StatusCode::kDataLoss);
}

TEST(FeatureCodecTest, NewerVersionIsFailedPrecondition) {
  std::string blob = EncodeFeatures(Extract(DescriptorKind::kOrb));
  blob[0] = static_cast<char>(kFeatureCodecVersion + 1);
  EXPECT_EQ(DecodeFeatures(blob).status().code(), absl::StatusCode::kFailedPrecondition);
}

TEST(FeatureCodecTest, WellFormedButInconsistentContentIsDataLoss) {
  // Encode does not validate, so these blobs carry a correct checksum.
  ImageFeatures outside = Extract(DescriptorKind::kOrb);
  outside.keypoints[3].u = 1000.0f;
  EXPECT_EQ(DecodeFeatures(EncodeFeatures(outside)).status().code(), absl::StatusCode::kDataLoss);

  ImageFeatures short_descriptors = Extract(DescriptorKind::kOrb);
  short_descriptors.descriptors = short_descriptors.descriptors.rowRange(0, 5).clone();
  EXPECT_EQ(DecodeFeatures(EncodeFeatures(short_descriptors)).status().code(),
            absl::StatusCode::kDataLoss);

  ImageFeatures wrong_width = Extract(DescriptorKind::kOrb);
  wrong_width.descriptors = wrong_width.descriptors.colRange(0, 16).clone();
  EXPECT_EQ(DecodeFeatures(EncodeFeatures(wrong_width)).status().code(),
            absl::StatusCode::kDataLoss);
}

// A reference CRC-32 (IEEE), bitwise, to forge blobs with a valid checksum.
uint32_t ReferenceCrc32(std::string_view data) {
  uint32_t c = 0xFFFFFFFFu;
  for (unsigned char byte : data) {
    c ^= byte;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
  }
  return c ^ 0xFFFFFFFFu;
}

std::string WithChecksum(std::string body) {
  const uint32_t crc = ReferenceCrc32(body);
  for (int shift = 0; shift < 32; shift += 8) body.push_back(static_cast<char>(crc >> shift));
  return body;
}

TEST(FeatureCodecTest, ChecksumIsStandardCrc32) {
  const std::string blob = EncodeFeatures(Extract(DescriptorKind::kOrb));
  EXPECT_EQ(WithChecksum(blob.substr(0, blob.size() - 4)), blob);
}

TEST(FeatureCodecTest, ForgedHeadersWithValidChecksumAreRejected) {
  // Random header fields behind a correct checksum: sizes that claim more data
  // than present must be rejected before anything is allocated.
  const std::string blob = EncodeFeatures(Extract(DescriptorKind::kOrb));
  const std::string body = blob.substr(0, blob.size() - 4);
  std::mt19937 rng(99);
  int accepted = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    std::string forged = body;
    const int fields = 1 + static_cast<int>(rng() % 3);
    for (int f = 0; f < fields; ++f) forged[1 + rng() % 17] = static_cast<char>(rng());
    const absl::StatusOr<ImageFeatures> decoded = DecodeFeatures(WithChecksum(forged));
    if (decoded.ok()) {
      ++accepted;  // Possible (e.g. a larger image size); must then be valid.
      EXPECT_TRUE(ValidateImageFeatures(*decoded).ok());
    } else {
      EXPECT_EQ(decoded.status().code(), absl::StatusCode::kDataLoss) << decoded.status();
    }
  }
  EXPECT_LT(accepted, 400);
  // A count of 2^32 - 1 features.
  std::string huge = body;
  for (int i = 12; i < 16; ++i) huge[i] = '\xff';
  EXPECT_EQ(DecodeFeatures(WithChecksum(huge)).status().code(), absl::StatusCode::kDataLoss);
}

}  // namespace
}  // namespace loopmap
