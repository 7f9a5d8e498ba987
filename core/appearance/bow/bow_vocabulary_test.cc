#include "core/appearance/bow/bow_vocabulary.h"

#include <bit>
#include <cstdlib>
#include <random>
#include <string>

#include "core/verification/image_features.h"
#include "gtest/gtest.h"
#include "opencv2/imgcodecs.hpp"

namespace loopmap {
namespace {

cv::Mat RandomDescriptors(int rows, uint32_t seed) {
  std::mt19937 rng(seed);
  cv::Mat d(rows, 32, CV_8U);
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < 32; ++c) d.at<uint8_t>(r, c) = static_cast<uint8_t>(rng());
  return d;
}

int Hamming(const cv::Mat& a, int ra, const BowVocabulary::Descriptor& w) {
  BowVocabulary::Descriptor d;
  std::memcpy(d.data(), a.ptr<uint8_t>(ra), 32);
  int n = 0;
  for (int i = 0; i < 4; ++i) n += std::popcount(d[i] ^ w[i]);
  return n;
}

TEST(BowVocabularyTest, RejectsRadiusOutsideTheLookupRange) {
  EXPECT_FALSE(BowVocabularyOptions{.radius_bits = 48}.Validate().ok());
  EXPECT_FALSE(BowVocabularyOptions{.radius_bits = -1}.Validate().ok());
  EXPECT_TRUE(BowVocabularyOptions{}.Validate().ok());
}

TEST(BowVocabularyTest, RejectsNonOrbDescriptors) {
  BowVocabulary vocabulary;
  EXPECT_FALSE(vocabulary.Quantize(cv::Mat(3, 128, CV_32F, 0.0f)).ok());
}

TEST(BowVocabularyTest, RepeatedDescriptorsDoNotGrowTheVocabulary) {
  BowVocabulary vocabulary;
  const cv::Mat d = RandomDescriptors(300, 1);
  ASSERT_TRUE(vocabulary.QuantizeAndGrow(d).ok());
  const size_t words = vocabulary.size();
  EXPECT_EQ(words, 300u);  // Random 256-bit strings are ~128 bits apart.
  auto again = vocabulary.QuantizeAndGrow(d);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(vocabulary.size(), words);
  for (int r = 0; r < 300; ++r) EXPECT_EQ((*again)[r], static_cast<BowWordId>(r));
}

// Multi-index hashing must find exactly the nearest word within the radius
// (ties: lowest id) that a linear scan finds.
TEST(BowVocabularyTest, LookupEqualsLinearScanForPerturbedDescriptors) {
  for (int radius : {15, 31, 47}) {
    BowVocabulary vocabulary(BowVocabularyOptions{.radius_bits = radius});
    const cv::Mat words = RandomDescriptors(400, 2);
    ASSERT_TRUE(vocabulary.QuantizeAndGrow(words).ok());
    std::mt19937 rng(3);
    cv::Mat queries = cv::Mat(400, 32, CV_8U);
    for (int r = 0; r < 400; ++r) {
      words.row(r).copyTo(queries.row(r));
      const int flips = static_cast<int>(rng() % 60);
      for (int f = 0; f < flips; ++f) queries.at<uint8_t>(r, rng() % 32) ^= 1u << (rng() % 8);
    }
    auto got = vocabulary.Quantize(queries);
    ASSERT_TRUE(got.ok());
    for (int r = 0; r < 400; ++r) {
      int best = radius + 1;
      BowWordId expected = kNoBowWord;
      for (BowWordId w = 0; w < vocabulary.size(); ++w) {
        const int d = Hamming(queries, r, vocabulary.word(w));
        if (d < best) best = d, expected = w;
      }
      EXPECT_EQ((*got)[r], expected)
          << "radius " << radius << " row " << r << " d "
          << ((*got)[r] == kNoBowWord ? -1 : Hamming(queries, r, vocabulary.word((*got)[r])));
    }
  }
}

// On real images the vocabulary grows with new views and saturates when the
// same images come again.
TEST(BowVocabularyTest, GrowsOnNewImagesThenSaturatesOnRepeatedOnes) {
  const char* data = std::getenv("LOOPMAP_DATA");
  if (data == nullptr) GTEST_SKIP() << "LOOPMAP_DATA not set";
  BowVocabulary vocabulary;
  std::vector<cv::Mat> descriptors;
  for (int i : {1, 2, 3}) {
    const std::string path =
        std::string(data) + "/images/rtabmap-samples-lcd/images/" + std::to_string(i) + ".jpg";
    const cv::Mat image = cv::imread(path, cv::IMREAD_COLOR);
    if (image.empty()) GTEST_SKIP() << "missing " << path;
    auto features = ExtractFeatures(image, PerspectiveFeatureOptions());
    ASSERT_TRUE(features.ok()) << features.status();
    descriptors.push_back(features->descriptors);
  }
  std::vector<size_t> sizes;
  for (const cv::Mat& d : descriptors) {
    ASSERT_TRUE(vocabulary.QuantizeAndGrow(d).ok());
    sizes.push_back(vocabulary.size());
  }
  EXPECT_GT(sizes[0], 100u);
  EXPECT_GT(sizes[1], sizes[0]);
  EXPECT_GT(sizes[2], sizes[1]);
  for (const cv::Mat& d : descriptors) ASSERT_TRUE(vocabulary.QuantizeAndGrow(d).ok());
  EXPECT_EQ(vocabulary.size(), sizes[2]);
}

}  // namespace
}  // namespace loopmap
