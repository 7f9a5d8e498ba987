#include "core/verification/image_features.h"

#include <chrono>
#include <cmath>
#include <cstdio>

#include "core/verification/testing/synthetic_panorama.h"
#include "gtest/gtest.h"
#include "opencv2/core.hpp"

namespace loopmap {
namespace {

using ::loopmap::testing::ShiftColumns;
using ::loopmap::testing::SyntheticPanorama;

FeatureOptions PanoramaOptions() { return PanoramaFeatureOptions(); }

TEST(ImageFeaturesTest, TunedOrbFindsManyFeaturesOnSmallPanorama) {
  const cv::Mat panorama = SyntheticPanorama(/*seed=*/1);
  const auto start = std::chrono::steady_clock::now();
  const absl::StatusOr<ImageFeatures> tuned = ExtractFeatures(panorama, PanoramaOptions());
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  ASSERT_TRUE(tuned.ok()) << tuned.status();

  // OpenCV's ORB defaults leave only rows 31..32 of a 64-row image usable.
  const absl::StatusOr<ImageFeatures> stock =
      ExtractFeatures(panorama, PerspectiveFeatureOptions());
  ASSERT_TRUE(stock.ok()) << stock.status();
  std::printf(
      "320x64 synthetic panorama: %zu ORB features tuned (%.2f ms), %zu with OpenCV "
      "defaults\n",
      tuned->keypoints.size(), ms, stock->keypoints.size());
  EXPECT_GE(tuned->keypoints.size(), 250u);
  EXPECT_LE(tuned->keypoints.size(), 500u);
  EXPECT_GT(tuned->keypoints.size(), 3 * stock->keypoints.size());
  EXPECT_TRUE(ValidateImageFeatures(*tuned).ok());
  EXPECT_EQ(tuned->image_width, 320);
  EXPECT_EQ(tuned->image_height, 64);
  EXPECT_EQ(tuned->kind, DescriptorKind::kOrb);
  EXPECT_EQ(tuned->descriptors.type(), CV_8U);
  EXPECT_EQ(tuned->descriptors.cols, 32);
}

TEST(ImageFeaturesTest, MaxFeaturesIsRespected) {
  FeatureOptions options = PanoramaOptions();
  options.max_features = 40;
  const absl::StatusOr<ImageFeatures> features = ExtractFeatures(SyntheticPanorama(2), options);
  ASSERT_TRUE(features.ok()) << features.status();
  EXPECT_LE(features->keypoints.size(), 40u);
  EXPECT_GE(features->keypoints.size(), 30u);
  EXPECT_EQ(features->descriptors.rows, static_cast<int>(features->keypoints.size()));
}

TEST(ImageFeaturesTest, SiftProducesFloatDescriptors) {
  FeatureOptions options = PanoramaOptions();
  options.kind = DescriptorKind::kSift;
  const cv::Mat panorama = SyntheticPanorama(3);
  const auto start = std::chrono::steady_clock::now();
  const absl::StatusOr<ImageFeatures> features = ExtractFeatures(panorama, options);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  ASSERT_TRUE(features.ok()) << features.status();
  std::printf("320x64 synthetic panorama: %zu SIFT features (%.2f ms)\n",
              features->keypoints.size(), ms);
  EXPECT_GE(features->keypoints.size(), 50u);
  EXPECT_EQ(features->kind, DescriptorKind::kSift);
  EXPECT_EQ(features->descriptors.type(), CV_32F);
  EXPECT_EQ(features->descriptors.cols, 128);
  EXPECT_TRUE(ValidateImageFeatures(*features).ok());
}

TEST(ImageFeaturesTest, WrapColumnsDetectsAcrossTheSeamAndFollowsShifts) {
  const cv::Mat panorama = SyntheticPanorama(4);
  const absl::StatusOr<ImageFeatures> plain = ExtractFeatures(panorama, FeatureOptions{});
  const absl::StatusOr<ImageFeatures> wrapped = ExtractFeatures(panorama, PanoramaOptions());
  ASSERT_TRUE(plain.ok() && wrapped.ok());
  auto near_seam = [](const ImageFeatures& f) {
    int n = 0;
    for (const FeaturePoint& p : f.keypoints) n += (p.u < 8 || p.u >= f.image_width - 8);
    return n;
  };
  EXPECT_EQ(near_seam(*plain), 0);  // Inside ORB's 15-pixel border.
  EXPECT_GT(near_seam(*wrapped), 0);

  // Shifting the image by k columns shifts (nearly) every keypoint by k.
  const int k = 100;
  const absl::StatusOr<ImageFeatures> shifted =
      ExtractFeatures(ShiftColumns(panorama, k), PanoramaOptions());
  ASSERT_TRUE(shifted.ok());
  int found = 0;
  for (const FeaturePoint& p : wrapped->keypoints) {
    const float u = std::fmod(p.u + k, 320.0f);
    for (const FeaturePoint& s : shifted->keypoints) {
      if (std::abs(s.u - u) < 1.0f && std::abs(s.v - p.v) < 1.0f) {
        ++found;
        break;
      }
    }
  }
  EXPECT_GE(found, 0.8 * wrapped->keypoints.size()) << found << " of " << wrapped->keypoints.size();
}

TEST(ImageFeaturesTest, ExtractionIsDeterministic) {
  const cv::Mat panorama = SyntheticPanorama(5);
  const absl::StatusOr<ImageFeatures> a = ExtractFeatures(panorama, PanoramaOptions());
  const absl::StatusOr<ImageFeatures> b = ExtractFeatures(panorama, PanoramaOptions());
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->keypoints, b->keypoints);
  EXPECT_EQ(cv::norm(a->descriptors, b->descriptors, cv::NORM_HAMMING), 0.0);
}

TEST(ImageFeaturesTest, TexturelessImageYieldsNoFeatures) {
  const cv::Mat grey(64, 320, CV_8UC1, cv::Scalar(128));
  const absl::StatusOr<ImageFeatures> features = ExtractFeatures(grey, PanoramaOptions());
  ASSERT_TRUE(features.ok()) << features.status();
  EXPECT_TRUE(features->keypoints.empty());
  EXPECT_EQ(features->descriptors.rows, 0);
  EXPECT_TRUE(ValidateImageFeatures(*features).ok());
}

TEST(ImageFeaturesTest, RejectsEmptyOrUnsupportedImages) {
  EXPECT_EQ(ExtractFeatures(cv::Mat(), FeatureOptions{}).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(
      ExtractFeatures(cv::Mat(64, 320, CV_32FC1, cv::Scalar(0)), FeatureOptions{}).status().code(),
      absl::StatusCode::kInvalidArgument);
  FeatureOptions bad;
  bad.max_features = 0;
  EXPECT_EQ(ExtractFeatures(SyntheticPanorama(6), bad).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(ImageFeaturesTest, OptionsValidation) {
  EXPECT_TRUE(FeatureOptions{}.Validate().ok());
  FeatureOptions scale;
  scale.orb_scale_factor = 1.0f;
  EXPECT_FALSE(scale.Validate().ok());
  FeatureOptions patch;
  patch.orb_patch_size = 2;
  EXPECT_FALSE(patch.Validate().ok());
  FeatureOptions sift;
  sift.sift_contrast_threshold = 0.0;
  EXPECT_FALSE(sift.Validate().ok());
}

TEST(ImageFeaturesTest, ValidateImageFeaturesCatchesInconsistency) {
  absl::StatusOr<ImageFeatures> features = ExtractFeatures(SyntheticPanorama(7), PanoramaOptions());
  ASSERT_TRUE(features.ok());
  ImageFeatures missing_row = *features;
  missing_row.keypoints.pop_back();
  EXPECT_FALSE(ValidateImageFeatures(missing_row).ok());
  ImageFeatures outside = *features;
  outside.keypoints[0].u = 320.0f;
  EXPECT_FALSE(ValidateImageFeatures(outside).ok());
  ImageFeatures no_size = *features;
  no_size.image_height = 0;
  EXPECT_FALSE(ValidateImageFeatures(no_size).ok());
}

}  // namespace
}  // namespace loopmap
