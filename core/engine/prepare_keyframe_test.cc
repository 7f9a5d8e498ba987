#include "core/engine/prepare_keyframe.h"

#include <cmath>
#include <limits>

#include "core/verification/testing/synthetic_panorama.h"
#include "gtest/gtest.h"
#include "opencv2/imgcodecs.hpp"

namespace loopmap {
namespace {

std::string Png(const cv::Mat& image) {
  std::vector<uint8_t> bytes;
  cv::imencode(".png", image, bytes);
  return std::string(bytes.begin(), bytes.end());
}

KeyframeInput Valid() {
  KeyframeInput input;
  input.map = "lab";
  input.robot_id = "r1";
  input.seq = 42;
  input.stamp = 1.0;
  input.T_odom_robot = {1, 2, 0.5};
  return input;
}

void ExpectInvalid(const KeyframeInput& input, const std::string& field) {
  const absl::StatusOr<PreparedKeyframe> prepared = PrepareKeyframe(input, EngineOptions{});
  ASSERT_FALSE(prepared.ok()) << "accepted bad " << field;
  EXPECT_EQ(prepared.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(prepared.status().message().find(field), std::string::npos) << prepared.status();
  EXPECT_NE(prepared.status().message().find("keyframe 42"), std::string::npos)
      << prepared.status();
}

TEST(PrepareKeyframeTest, ValidKeyframeWithoutImageNeedsNoDecoding) {
  const auto prepared = PrepareKeyframe(Valid(), EngineOptions{});
  ASSERT_TRUE(prepared.ok()) << prepared.status();
  EXPECT_TRUE(prepared->image.empty());
  EXPECT_FALSE(prepared->features.has_value());
}

TEST(PrepareKeyframeTest, PanoramaIsDecodedAndItsFeaturesExtracted) {
  KeyframeInput input = Valid();
  input.image = Png(testing::SyntheticPanorama(3));
  input.panoramic = true;
  const auto prepared = PrepareKeyframe(input, EngineOptions{});
  ASSERT_TRUE(prepared.ok()) << prepared.status();
  EXPECT_EQ(prepared->image.cols, 320);
  ASSERT_TRUE(prepared->features.has_value());
  EXPECT_GT(prepared->features->keypoints.size(), 100u);
}

TEST(PrepareKeyframeTest, NonFiniteOdometryNamesTheField) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  KeyframeInput input = Valid();
  input.T_odom_robot.x = nan;
  ExpectInvalid(input, "odometry.x");
  input = Valid();
  input.T_odom_robot.y = inf;
  ExpectInvalid(input, "odometry.y");
  input = Valid();
  input.T_odom_robot.theta = nan;
  ExpectInvalid(input, "odometry.theta");
  input = Valid();
  input.stamp = -inf;
  ExpectInvalid(input, "stamp");
}

TEST(PrepareKeyframeTest, BadCovariancesAreRefused) {
  KeyframeInput input = Valid();
  input.odometry_covariance = {1, 0, 0, 0, 1, 0, 0, 0};
  ExpectInvalid(input, "odometry_covariance");
  input.odometry_covariance = {-1, 0, 0, 0, 1, 0, 0, 0, 1};
  ExpectInvalid(input, "odometry_covariance[0]");
  input.odometry_covariance = {1, 0, 0, 0, 1e9, 0, 0, 0, 1};
  ExpectInvalid(input, "odometry_covariance[4]");
}

TEST(PrepareKeyframeTest, EmptyUndecodableAndOversizedImagesAreRefused) {
  KeyframeInput input = Valid();
  input.panoramic = true;  // Says an image comes, but sends none.
  ExpectInvalid(input, "image");
  input.image = "definitely not a png";
  ExpectInvalid(input, "image");
  EngineOptions small;
  small.decode.max_bytes = 1000;
  input.image = Png(testing::SyntheticPanorama(1));
  const auto prepared = PrepareKeyframe(input, small);
  ASSERT_FALSE(prepared.ok());
  EXPECT_NE(prepared.status().message().find("over the limit"), std::string::npos);
}

TEST(PrepareKeyframeTest, DepthMustMatchTheImageColumns) {
  KeyframeInput input = Valid();
  input.image = Png(testing::SyntheticPanorama(1));
  input.panoramic = true;
  input.depth.assign(100, 2.0f);
  ExpectInvalid(input, "depth");
  input.depth.assign(320, 2.0f);
  input.depth[7] = std::numeric_limits<float>::quiet_NaN();
  ExpectInvalid(input, "depth[7]");
  input.depth[7] = -0.5f;
  ExpectInvalid(input, "depth[7] = -0.5 is negative");
  // 0 and infinity are "no return", not errors.
  input.depth[7] = 0.0f;
  input.depth[8] = std::numeric_limits<float>::infinity();
  EXPECT_TRUE(PrepareKeyframe(input, EngineOptions()).ok());
}

TEST(PrepareKeyframeTest, BadPositionPriorIsRefused) {
  KeyframeInput input = Valid();
  input.position_prior = PositionPrior{1.0, 2.0, 0.0};
  ExpectInvalid(input, "position_prior.sigma_m");
  input.position_prior = PositionPrior{std::nan(""), 2.0, 1.0};
  ExpectInvalid(input, "position_prior.x");
}

TEST(PrepareKeyframeTest, MissingIdentityIsRefused) {
  KeyframeInput input = Valid();
  input.map.clear();
  ExpectInvalid(input, "map");
  input = Valid();
  input.robot_id.clear();
  ExpectInvalid(input, "robot_id");
  input = Valid();
  input.seq = -1;
  const auto prepared = PrepareKeyframe(input, EngineOptions{});
  ASSERT_FALSE(prepared.ok());
  EXPECT_NE(prepared.status().message().find("seq is negative"), std::string::npos);
}

}  // namespace
}  // namespace loopmap
