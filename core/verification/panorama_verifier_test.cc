#include "core/verification/panorama_verifier.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "core/panorama.h"
#include "core/types.h"
#include "core/verification/testing/synthetic_panorama.h"
#include "gtest/gtest.h"
#include "opencv2/core.hpp"
#include "opencv2/imgproc.hpp"

namespace loopmap {
namespace {

using ::loopmap::testing::AddNoise;
using ::loopmap::testing::ShiftColumns;
using ::loopmap::testing::SyntheticPanorama;

constexpr int kWidth = 320;
constexpr double kOneDegree = std::numbers::pi / 180.0;

ImageFeatures Features(const cv::Mat& image, DescriptorKind kind = DescriptorKind::kOrb) {
  FeatureOptions options;
  options.kind = kind;
  options.wrap_columns = true;
  absl::StatusOr<ImageFeatures> features = ExtractFeatures(image, options);
  EXPECT_TRUE(features.ok()) << features.status();
  return *std::move(features);
}

TEST(PanoramaVerifierTest, RecoversHeadingFromCircularShift) {
  const cv::Mat place = SyntheticPanorama(/*seed=*/31);
  const ImageFeatures candidate = Features(place);
  for (int k : {0, 7, 45, -80, 123, 159, 160}) {
    // Noise (sigma 4 grey levels, +6 brightness) so descriptors differ a bit.
    const ImageFeatures query = Features(AddNoise(ShiftColumns(place, k), 100 + k, 4.0, 6.0));
    const auto start = std::chrono::steady_clock::now();
    const PanoramaVerification v = VerifyPanoramaPair(query, candidate, PanoramaVerifierOptions{});
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    const double expected = PanoramaHeadingFromShift(k, kWidth);
    std::printf(
        "shift %4d: %zu/%zu features, %d matches, %d inliers, heading %.4f rad "
        "(expected %.4f), sigma %.4f rad, %.2f ms\n",
        k, query.keypoints.size(), candidate.keypoints.size(), v.matches, v.inliers,
        v.heading_change_rad, expected, v.heading_sigma_rad, ms);
    EXPECT_LT(std::abs(WrapAngle(v.heading_change_rad - expected)), kOneDegree) << "shift " << k;
    EXPECT_GE(v.inliers, 100) << "shift " << k;
    EXPECT_GE(v.inlier_ratio, 0.7) << "shift " << k;
    EXPECT_TRUE(v.accepted) << v.reason;
    EXPECT_EQ(v.inlier_matches.size(), static_cast<size_t>(v.inliers));
    EXPECT_GT(v.heading_sigma_rad, 0.0);
    EXPECT_LT(v.heading_sigma_rad, 2 * kOneDegree);
    EXPECT_GT(v.heading_change_rad, -std::numbers::pi);
    EXPECT_LE(v.heading_change_rad, std::numbers::pi);
  }
}

TEST(PanoramaVerifierTest, SiftAlsoRecoversHeading) {
  const cv::Mat place = SyntheticPanorama(32);
  const int k = -57;
  const PanoramaVerification v = VerifyPanoramaPair(
      Features(AddNoise(ShiftColumns(place, k), 5, 3.0, 0.0), DescriptorKind::kSift),
      Features(place, DescriptorKind::kSift), PanoramaVerifierOptions{});
  std::printf("SIFT shift %d: %d matches, %d inliers, heading %.4f rad\n", k, v.matches, v.inliers,
              v.heading_change_rad);
  EXPECT_LT(std::abs(WrapAngle(v.heading_change_rad - PanoramaHeadingFromShift(k, kWidth))),
            kOneDegree);
  EXPECT_TRUE(v.accepted) << v.reason;
}

TEST(PanoramaVerifierTest, UnrelatedPlaceHasFewInliers) {
  const cv::Mat place = SyntheticPanorama(41);
  const ImageFeatures candidate = Features(place);
  const PanoramaVerification same =
      VerifyPanoramaPair(Features(AddNoise(ShiftColumns(place, 30), 1, 4.0, 6.0)), candidate,
                         PanoramaVerifierOptions{});
  int worst = 0;
  for (uint64_t seed : {42, 43, 44, 45, 46}) {
    const PanoramaVerification other =
        VerifyPanoramaPair(Features(SyntheticPanorama(seed)), candidate, PanoramaVerifierOptions{});
    std::printf(
        "unrelated seed %d: %d matches, %d inliers (same place: %d matches, %d "
        "inliers): %s\n",
        static_cast<int>(seed), other.matches, other.inliers, same.matches, same.inliers,
        other.reason.c_str());
    EXPECT_FALSE(other.accepted) << other.reason;
    worst = std::max(worst, other.inliers);
  }
  EXPECT_LT(worst, 20);
  EXPECT_LT(5 * worst, same.inliers);
}

TEST(PanoramaVerifierTest, RowOffsetMatchesDoNotCount) {
  // Shifting rows (not a heading change) keeps descriptors matching but must
  // not produce a consensus.
  const cv::Mat place = SyntheticPanorama(51);
  cv::Mat moved;
  const cv::Mat shift = (cv::Mat_<double>(2, 3) << 1, 0, 0, 0, 1, 16);
  cv::warpAffine(place, moved, shift, place.size(), cv::INTER_NEAREST, cv::BORDER_REFLECT);
  const PanoramaVerification v =
      VerifyPanoramaPair(Features(moved), Features(place), PanoramaVerifierOptions{});
  std::printf("rows moved by 16: %d matches, %d inliers\n", v.matches, v.inliers);
  EXPECT_GT(v.matches, 50);
  EXPECT_LT(v.inliers, 20);
  EXPECT_FALSE(v.accepted);
}

TEST(PanoramaVerifierTest, DeterministicAlsoWhenSampling) {
  const cv::Mat place = SyntheticPanorama(61);
  const ImageFeatures query = Features(AddNoise(ShiftColumns(place, 90), 2, 4.0, 0.0));
  const ImageFeatures candidate = Features(place);
  PanoramaVerifierOptions sampled;
  sampled.max_hypotheses = 15;  // Fewer than the matches: random hypotheses.
  const PanoramaVerification a = VerifyPanoramaPair(query, candidate, sampled);
  const PanoramaVerification b = VerifyPanoramaPair(query, candidate, sampled);
  EXPECT_EQ(a.inliers, b.inliers);
  EXPECT_EQ(a.heading_change_rad, b.heading_change_rad);
  EXPECT_EQ(a.inlier_matches, b.inlier_matches);
  EXPECT_GT(a.matches, sampled.max_hypotheses);
  EXPECT_LT(std::abs(WrapAngle(a.heading_change_rad - PanoramaHeadingFromShift(90, kWidth))),
            kOneDegree);
}

TEST(PanoramaVerifierTest, RejectionsCarryReasons) {
  const ImageFeatures place = Features(SyntheticPanorama(71));
  PanoramaVerifierOptions strict;
  strict.min_inliers = 100000;
  const PanoramaVerification too_few = VerifyPanoramaPair(place, place, strict);
  EXPECT_FALSE(too_few.accepted);
  EXPECT_NE(too_few.reason.find("inliers < 100000"), std::string::npos) << too_few.reason;

  const ImageFeatures wide = Features(cv::Mat(SyntheticPanorama(72, 640, 64)));
  const PanoramaVerification sizes = VerifyPanoramaPair(place, wide, PanoramaVerifierOptions{});
  EXPECT_FALSE(sizes.accepted);
  EXPECT_NE(sizes.reason.find("sizes differ"), std::string::npos) << sizes.reason;

  const ImageFeatures sift = Features(SyntheticPanorama(71), DescriptorKind::kSift);
  const PanoramaVerification kinds = VerifyPanoramaPair(place, sift, PanoramaVerifierOptions{});
  EXPECT_FALSE(kinds.accepted);
  EXPECT_EQ(kinds.matches, 0);
  EXPECT_NE(kinds.reason.find("descriptor kind"), std::string::npos) << kinds.reason;

  PanoramaVerifierOptions invalid;
  invalid.heading_tolerance_rad = 0.0;
  EXPECT_FALSE(invalid.Validate().ok());
  const PanoramaVerification bad = VerifyPanoramaPair(place, place, invalid);
  EXPECT_FALSE(bad.accepted);
  EXPECT_NE(bad.reason.find("heading_tolerance_rad"), std::string::npos) << bad.reason;
}

TEST(PanoramaVerifierTest, FeaturelessPairIsRejectedNotAnError) {
  const ImageFeatures blank = Features(cv::Mat(64, kWidth, CV_8UC3, cv::Scalar::all(90)));
  const PanoramaVerification v = VerifyPanoramaPair(blank, blank, PanoramaVerifierOptions{});
  EXPECT_FALSE(v.accepted);
  EXPECT_EQ(v.matches, 0);
  EXPECT_EQ(v.inliers, 0);
  EXPECT_EQ(v.inlier_ratio, 0.0);
  EXPECT_NE(v.reason.find("rejected: 0 inliers"), std::string::npos) << v.reason;
}

}  // namespace
}  // namespace loopmap
