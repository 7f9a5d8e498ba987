#include "core/appearance/bow/bow_vocabulary.h"

#include <bit>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>

#include "core/verification/image_features.h"
#include "gtest/gtest.h"
#include "opencv2/imgcodecs.hpp"
#include "tests/testing/real_data.h"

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
    BowVocabulary vocabulary(
        BowVocabularyOptions{.radius_bits = radius, .lookup = BowLookup::kExact});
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

// The cell lookup probing every cell is a linear scan, so it must agree
// with one exactly; probing 2 of 16 cells, it scans far fewer words and
// still finds most nearest words (random words: cells are balanced).
TEST(BowVocabularyTest, CellLookupIsExactWhenEveryCellIsProbedAndBoundedOtherwise) {
  const cv::Mat words = RandomDescriptors(400, 2);
  std::mt19937 rng(3);
  cv::Mat queries = cv::Mat(400, 32, CV_8U);
  for (int r = 0; r < 400; ++r) {
    words.row(r).copyTo(queries.row(r));
    const int flips = static_cast<int>(rng() % 40);
    for (int f = 0; f < flips; ++f) queries.at<uint8_t>(r, rng() % 32) ^= 1u << (rng() % 8);
  }
  const BowVocabularyOptions all{.lookup = BowLookup::kCells, .cells = 16, .probe_cells = 16};
  BowVocabulary exact(all);
  ASSERT_TRUE(exact.QuantizeAndGrow(words).ok());
  ASSERT_EQ(exact.size(), 400u);
  auto got = exact.Quantize(queries);
  ASSERT_TRUE(got.ok());
  for (int r = 0; r < 400; ++r) {
    int best = all.radius_bits + 1;
    BowWordId expected = kNoBowWord;
    for (BowWordId w = 0; w < exact.size(); ++w) {
      const int d = Hamming(queries, r, exact.word(w));
      if (d < best) best = d, expected = w;
    }
    EXPECT_EQ((*got)[r], expected) << "row " << r;
  }
  BowVocabulary probed(
      BowVocabularyOptions{.lookup = BowLookup::kCells, .cells = 16, .probe_cells = 2});
  ASSERT_TRUE(probed.QuantizeAndGrow(words).ok());
  auto approximate = probed.Quantize(queries);
  ASSERT_TRUE(approximate.ok());
  int same = 0;
  for (int r = 0; r < 400; ++r) same += (*approximate)[r] == (*got)[r];
  // The centres are words too, and a word is always found from itself.
  for (int r = 0; r < 16; ++r) EXPECT_EQ((*approximate)[r], static_cast<BowWordId>(r));
  EXPECT_GT(same, 400 * 2 / 16) << same;  // Better than the probed fraction of words.
  std::printf("cells: %d of 400 lookups agree with the exact scan\n", same);
  const BowVocabularyOptions too_many_probes{
      .lookup = BowLookup::kCells, .cells = 4, .probe_cells = 5};
  EXPECT_FALSE(too_many_probes.Validate().ok());
}

// On real images the vocabulary grows with new views and saturates when the
// same images come again.
TEST(BowVocabularyTest, GrowsOnNewRealDataImagesThenSaturatesOnRepeatedOnes) {
  BowVocabulary vocabulary;
  std::vector<cv::Mat> descriptors;
  for (int i : {1, 2, 3}) {
    const absl::StatusOr<std::filesystem::path> path =
        testing::RealDataPath("images/rtabmap-samples-lcd/images/" + std::to_string(i) + ".jpg");
    ASSERT_TRUE(path.ok()) << path.status();
    const cv::Mat image = cv::imread(path->string(), cv::IMREAD_COLOR);
    ASSERT_FALSE(image.empty()) << *path << " does not decode";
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
