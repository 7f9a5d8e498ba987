#include "core/appearance/image_codec.h"

#include <string>
#include <vector>

#include "core/appearance/testing/synthetic_scene.h"
#include "gtest/gtest.h"
#include "opencv2/core.hpp"
#include "opencv2/imgcodecs.hpp"

namespace loopmap {
namespace {

std::string Encode(const cv::Mat& image, const std::string& extension) {
  std::vector<uchar> buffer;
  EXPECT_TRUE(cv::imencode(extension, image, buffer));
  return std::string(buffer.begin(), buffer.end());
}

void ExpectInvalid(const absl::StatusOr<cv::Mat>& result, std::string_view needle) {
  ASSERT_FALSE(result.ok());
  EXPECT_EQ(result.status().code(), absl::StatusCode::kInvalidArgument) << result.status();
  EXPECT_NE(std::string(result.status().message()).find(needle), std::string::npos)
      << "message \"" << result.status().message() << "\" does not mention \"" << needle << "\"";
}

TEST(ImageCodecTest, DecodesPngLosslesslyToBgr) {
  const cv::Mat scene = testing::MakeSyntheticScene(1, 96, 64);
  absl::StatusOr<cv::Mat> decoded = DecodeImage(Encode(scene, ".png"), ImageDecodeOptions{});
  ASSERT_TRUE(decoded.ok()) << decoded.status();
  ASSERT_EQ(decoded->type(), CV_8UC3);
  EXPECT_EQ(cv::norm(*decoded, scene, cv::NORM_INF), 0.0);
}

TEST(ImageCodecTest, DecodesJpegToBgrOfTheSameSize) {
  const cv::Mat scene = testing::MakeSyntheticScene(2, 160, 120);
  absl::StatusOr<cv::Mat> decoded = DecodeImage(Encode(scene, ".jpg"), ImageDecodeOptions{});
  ASSERT_TRUE(decoded.ok()) << decoded.status();
  ASSERT_EQ(decoded->type(), CV_8UC3);
  ASSERT_EQ(decoded->size(), scene.size());
  EXPECT_LT(cv::norm(*decoded, scene, cv::NORM_L1) / scene.total() / 3, 12.0);
}

TEST(ImageCodecTest, ConvertsGreyAlphaAndSixteenBitToEightBitBgr) {
  const cv::Mat grey(20, 30, CV_8UC1, cv::Scalar(77));
  absl::StatusOr<cv::Mat> from_grey = DecodeImage(Encode(grey, ".png"), ImageDecodeOptions{});
  ASSERT_TRUE(from_grey.ok()) << from_grey.status();
  ASSERT_EQ(from_grey->type(), CV_8UC3);
  EXPECT_EQ(from_grey->at<cv::Vec3b>(5, 5), cv::Vec3b(77, 77, 77));

  const cv::Mat bgra(20, 30, CV_8UC4, cv::Scalar(10, 20, 30, 128));
  absl::StatusOr<cv::Mat> from_bgra = DecodeImage(Encode(bgra, ".png"), ImageDecodeOptions{});
  ASSERT_TRUE(from_bgra.ok()) << from_bgra.status();
  ASSERT_EQ(from_bgra->type(), CV_8UC3);
  EXPECT_EQ(from_bgra->at<cv::Vec3b>(5, 5), cv::Vec3b(10, 20, 30));

  const cv::Mat deep(20, 30, CV_16UC3, cv::Scalar(256 * 40, 256 * 50, 256 * 60));
  absl::StatusOr<cv::Mat> from_deep = DecodeImage(Encode(deep, ".png"), ImageDecodeOptions{});
  ASSERT_TRUE(from_deep.ok()) << from_deep.status();
  ASSERT_EQ(from_deep->type(), CV_8UC3);
  EXPECT_EQ(from_deep->at<cv::Vec3b>(5, 5), cv::Vec3b(40, 50, 60));
}

TEST(ImageCodecTest, RejectsEmptyInput) {
  ExpectInvalid(DecodeImage("", ImageDecodeOptions{}), "empty");
}

TEST(ImageCodecTest, RejectsOversizedInputBeforeDecoding) {
  const std::string png = Encode(testing::MakeSyntheticScene(3, 64, 64), ".png");
  ImageDecodeOptions options;
  options.max_bytes = png.size() - 1;
  ExpectInvalid(DecodeImage(png, options), "over the limit");
  options.max_bytes = png.size();
  EXPECT_TRUE(DecodeImage(png, options).ok());
}

TEST(ImageCodecTest, RejectsGarbageThatIsNeitherJpegNorPng) {
  ExpectInvalid(DecodeImage("hello, this is not an image", ImageDecodeOptions{}),
                "neither JPEG nor PNG");
  // BMP is a format OpenCV could decode, but outside bytes only reach JPEG/PNG.
  ExpectInvalid(DecodeImage(Encode(cv::Mat(8, 8, CV_8UC3), ".bmp"), ImageDecodeOptions{}),
                "neither JPEG nor PNG");
}

TEST(ImageCodecTest, RejectsTruncatedJpegAndPng) {
  const cv::Mat scene = testing::MakeSyntheticScene(4, 64, 48);
  for (const char* extension : {".jpg", ".png"}) {
    const std::string bytes = Encode(scene, extension);
    ExpectInvalid(DecodeImage(bytes.substr(0, bytes.size() * 2 / 3), ImageDecodeOptions{}),
                  "truncated");
    ExpectInvalid(DecodeImage(bytes.substr(0, 12), ImageDecodeOptions{}), "truncated");
  }
}

TEST(ImageCodecTest, RejectsCorruptPngData) {
  std::string png = Encode(testing::MakeSyntheticScene(5, 64, 48), ".png");
  for (size_t i = 60; i < 90; ++i) png[i] = static_cast<char>(png[i] ^ 0x5a);
  ExpectInvalid(DecodeImage(png, ImageDecodeOptions{}), "could not be decoded");
}

TEST(ImageCodecTest, RejectsTooManyPixelsFromTheHeader) {
  ImageDecodeOptions options;
  options.max_pixels = 64 * 48 - 1;
  ExpectInvalid(DecodeImage(Encode(testing::MakeSyntheticScene(6, 64, 48), ".jpg"), options),
                "64x48 pixels, over the limit");
  // A tiny PNG claiming to be 100000 x 100000 is refused without decoding.
  std::string bomb = Encode(cv::Mat(4, 4, CV_8UC3, cv::Scalar(1, 2, 3)), ".png");
  for (const int offset : {16, 20}) {
    bomb[offset] = 0x00;
    bomb[offset + 1] = 0x01;
    bomb[offset + 2] = static_cast<char>(0x86);
    bomb[offset + 3] = static_cast<char>(0xa0);
  }
  ExpectInvalid(DecodeImage(bomb, ImageDecodeOptions{}), "100000x100000");
}

TEST(ImageCodecTest, RejectsInvalidOptions) {
  ImageDecodeOptions options;
  options.max_bytes = 0;
  ExpectInvalid(DecodeImage("x", options), "max_bytes");
  options = ImageDecodeOptions{};
  options.max_pixels = 0;
  ExpectInvalid(DecodeImage("x", options), "max_pixels");
}

}  // namespace
}  // namespace loopmap
