#include "core/verification/perspective_verifier.h"

#include <filesystem>
#include <string>

#include "gtest/gtest.h"
#include "opencv2/imgcodecs.hpp"
#include "opencv2/imgproc.hpp"
#include "tests/testing/real_data.h"

namespace loopmap {
namespace {

absl::StatusOr<ImageFeatures> SampleFeatures(int image) {
  const absl::StatusOr<std::filesystem::path> path =
      testing::RealDataPath("images/rtabmap-samples-lcd/images/" + std::to_string(image) + ".jpg");
  if (!path.ok()) return path.status();
  const cv::Mat bgr = cv::imread(path->string(), cv::IMREAD_COLOR);
  if (bgr.empty()) return absl::DataLossError(path->string() + " does not decode");
  return ExtractFeatures(bgr, PerspectiveFeatureOptions());
}

TEST(PerspectiveVerifierTest, RejectsInvalidOptions) {
  PerspectiveVerifierOptions options;
  options.min_inliers = 7;
  EXPECT_FALSE(options.Validate().ok());
  options = {};
  options.confidence = 1.0;
  EXPECT_FALSE(options.Validate().ok());
  options = {};
  options.model = PerspectiveModel::kHomography;
  options.min_inliers = 4;
  EXPECT_TRUE(options.Validate().ok());
}

TEST(PerspectiveVerifierTest, TooFewFeaturesIsARejectionNotAnError) {
  ImageFeatures empty;
  empty.image_width = 10;
  empty.image_height = 10;
  empty.descriptors = cv::Mat(0, 32, CV_8U);
  auto result = VerifyPerspective(empty, empty, PerspectiveVerifierOptions{});
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_FALSE(result->accepted);
  EXPECT_EQ(result->inliers, 0);
  EXPECT_NE(result->reason.find("matches"), std::string::npos);
}

// 41 closes a loop with 1 (samples_GT.bmp); 41 and 20 are different places.
TEST(PerspectiveVerifierTest, AcceptsARealDataRevisitAndRejectsADifferentPlace) {
  auto q = SampleFeatures(41), loop = SampleFeatures(1), other = SampleFeatures(20);
  ASSERT_TRUE(q.ok()) << q.status();
  ASSERT_TRUE(loop.ok()) << loop.status();
  ASSERT_TRUE(other.ok()) << other.status();
  for (PerspectiveModel model : {PerspectiveModel::kFundamental, PerspectiveModel::kHomography}) {
    PerspectiveVerifierOptions options;
    options.model = model;
    auto same = VerifyPerspective(*q, *loop, options);
    auto different = VerifyPerspective(*q, *other, options);
    ASSERT_TRUE(same.ok() && different.ok());
    EXPECT_TRUE(same->accepted) << same->reason;
    EXPECT_FALSE(different->accepted) << different->reason;
    EXPECT_GT(same->inliers, 2 * different->inliers);
    EXPECT_GT(same->inlier_ratio, different->inlier_ratio);
  }
}

}  // namespace
}  // namespace loopmap
