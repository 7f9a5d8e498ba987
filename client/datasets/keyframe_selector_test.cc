#include "client/datasets/keyframe_selector.h"

#include <vector>

#include "gtest/gtest.h"

namespace loopmap {
namespace {

TEST(KeyframeSelectorTest, FirstPoseIsAlwaysAKeyframe) {
  KeyframeSelector selector;
  EXPECT_TRUE(selector.Offer({5, 5, 1}));
  EXPECT_FALSE(selector.Offer({5, 5, 1}));
}

TEST(KeyframeSelectorTest, StraightLineGivesOneKeyframePerHalfMetre) {
  std::vector<Pose2> poses;
  for (int i = 0; i <= 100; ++i) poses.push_back({0.1 * i, 0, 0});
  // 0.1 m steps: keyframes at 0, 0.5, ..., 10.0 m (accumulated rounding may
  // defer a step by one sample, never more).
  const std::vector<size_t> k = SelectKeyframes(poses);
  ASSERT_GE(k.size(), 17u);
  ASSERT_LE(k.size(), 21u);
  EXPECT_EQ(k[0], 0u);
  for (size_t i = 1; i < k.size(); ++i) EXPECT_LE(k[i] - k[i - 1], 6u);
}

TEST(KeyframeSelectorTest, TurningInPlaceMakesKeyframesByRotation) {
  std::vector<Pose2> poses;
  for (int i = 0; i <= 40; ++i) poses.push_back({1, 1, WrapAngle(0.1 * i)});
  // 4 rad of turning at 0.35 rad per keyframe: a keyframe every 4th sample.
  EXPECT_EQ(SelectKeyframes(poses), (std::vector<size_t>{0, 4, 8, 12, 16, 20, 24, 28, 32, 36, 40}));
}

TEST(KeyframeSelectorTest, JitterInPlaceAddsNoKeyframes) {
  std::vector<Pose2> poses;
  for (int i = 0; i < 100; ++i) poses.push_back({0.2 * (i % 2), 0, 0.1 * (i % 2)});
  EXPECT_EQ(SelectKeyframes(poses).size(), 1u);
}

TEST(KeyframeSelectorTest, NonPositiveThresholdsAreInvalid) {
  EXPECT_FALSE((KeyframeSelectorOptions{.min_translation_m = 0}).Validate().ok());
  EXPECT_FALSE((KeyframeSelectorOptions{.min_rotation_rad = -1}).Validate().ok());
  EXPECT_TRUE(KeyframeSelectorOptions{}.Validate().ok());
}

}  // namespace
}  // namespace loopmap
