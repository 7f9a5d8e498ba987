#include "client/sim/run_picture.h"

#include "gtest/gtest.h"
#include "opencv2/imgproc.hpp"

namespace loopmap::sim {
namespace {

int CountColour(const cv::Mat& image, const cv::Scalar& bgr) {
  cv::Mat mask;
  cv::inRange(image, bgr, bgr, mask);
  return cv::countNonZero(mask);
}

TEST(RenderRunPictureTest, DrawsClosuresByStateAndValidationStretches) {
  absl::StatusOr<World> world = MakeWorld("loop");
  ASSERT_TRUE(world.ok());
  RunPictureInput input;
  input.truth = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}, {4, 0, 0}};
  input.estimate = {{0, 0.5, 0}, {1, 0.5, 0}, {2, 0.5, 0}, {3, 0.5, 0}, {4, 0.5, 0}};
  input.validating = {false, false, true, true, false};
  RunPictureInput without = input;
  input.closures = {{{0, 9, 0}, {6.5, 9, 0}, RunClosureState::kAccepted, false},
                    {{-6.5, 0, 0}, {-6.5, 9, 0}, RunClosureState::kRevoked, true}};
  const cv::Mat with_closures = RenderRunPicture(*world, input);
  const cv::Mat plain = RenderRunPicture(*world, without);
  EXPECT_EQ(with_closures.size(), plain.size());
  EXPECT_GT(CountColour(with_closures, kRunAcceptedBgr), CountColour(plain, kRunAcceptedBgr) + 100);
  EXPECT_GT(CountColour(with_closures, kRunRevokedBgr), CountColour(plain, kRunRevokedBgr) + 100);
  EXPECT_GT(CountColour(plain, kRunValidationBgr), 40);  // 2 m of 2 px line, plus the legend.
  EXPECT_GT(CountColour(plain, kRunEstimateBgr), 100);
}

}  // namespace
}  // namespace loopmap::sim
