#include "client/sim/wall_texture.h"

#include <set>
#include <vector>

#include "gtest/gtest.h"
#include "opencv2/features2d.hpp"
#include "opencv2/imgproc.hpp"

namespace loopmap::sim {
namespace {

double MeanAbsDiff(const cv::Mat& a, const cv::Mat& b) {
  cv::Mat diff;
  cv::absdiff(a, b, diff);
  const cv::Scalar m = cv::mean(diff);
  return (m[0] + m[1] + m[2]) / 3.0;
}

TEST(WallTextureTest, SameSeedGivesTheSameImage) {
  const WallTexture a = WallTexture::Generate(42), b = WallTexture::Generate(42);
  EXPECT_EQ(MeanAbsDiff(a.image(), b.image()), 0.0);
}

TEST(WallTextureTest, DifferentSeedsGiveDifferentImages) {
  const WallTexture a = WallTexture::Generate(1), b = WallTexture::Generate(2);
  EXPECT_GT(MeanAbsDiff(a.image(), b.image()), 40.0);
}

TEST(WallTextureTest, IsRichInCornersAndColours) {
  const WallTexture texture = WallTexture::Generate(7);
  const cv::Mat& image = texture.image();
  EXPECT_EQ(image.cols, 384);  // 6 m at 64 px/m.
  EXPECT_EQ(image.rows, 160);  // 2.5 m.
  std::vector<cv::KeyPoint> keypoints;
  cv::ORB::create(1000)->detect(image, keypoints);
  // Default ORB (31 px border) on one 6 m tile; the panoramas built from
  // these are checked in renderer_test.
  EXPECT_GT(keypoints.size(), 150u);
  // Distinct colours: count occupied cells of a coarse 4x4x4 BGR histogram.
  std::set<int> cells;
  for (int y = 0; y < image.rows; ++y) {
    for (int x = 0; x < image.cols; ++x) {
      const cv::Vec3b p = image.at<cv::Vec3b>(y, x);
      cells.insert((p[0] / 64) * 16 + (p[1] / 64) * 4 + p[2] / 64);
    }
  }
  EXPECT_GE(cells.size(), 15u);
}

TEST(WallTextureTest, WideFootprintAveragesInsteadOfAliasing) {
  const WallTexture texture = WallTexture::Generate(3);
  // A 4 m footprint sees (nearly) the whole tile: its average, not one texel.
  const cv::Vec3f wide = texture.Sample(3.0, 1.25, 4.0);
  const cv::Scalar mean = texture.MeanColour();
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(wide[c], mean[c], 40.0) << "channel " << c;
  // A tiny footprint reproduces the texel at a pixel centre exactly.
  const int px = 100, py = 50;
  const cv::Vec3f fine = texture.Sample((px + 0.5) / 64.0, 2.5 - (py + 0.5) / 64.0, 0.001);
  const cv::Vec3b texel = texture.image().at<cv::Vec3b>(py, px);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(fine[c], texel[c], 1e-3) << "channel " << c;
}

TEST(WallTextureTest, SWrapsEveryTileWidth) {
  const WallTexture texture = WallTexture::Generate(5);
  const cv::Vec3f a = texture.Sample(1.3, 1.0, 0.01), b = texture.Sample(1.3 + 6.0, 1.0, 0.01);
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(a[c], b[c], 1e-3);
}

TEST(WallTextureOptionsTest, RejectsNonPositiveAndHugeSizes) {
  EXPECT_TRUE(WallTextureOptions{}.Validate().ok());
  EXPECT_FALSE((WallTextureOptions{0.0, 2.5, 64.0}).Validate().ok());
  EXPECT_FALSE((WallTextureOptions{6.0, 2.5, -1.0}).Validate().ok());
  EXPECT_FALSE((WallTextureOptions{1000.0, 100.0, 64.0}).Validate().ok());
}

}  // namespace
}  // namespace loopmap::sim
