#include "core/appearance/haar_signature.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <iterator>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "core/appearance/image_codec.h"
#include "core/appearance/testing/synthetic_scene.h"
#include "gtest/gtest.h"
#include "opencv2/core.hpp"
#include "tests/testing/real_data.h"

namespace loopmap {
namespace {

using ::loopmap::testing::MakeSyntheticScene;
using ::loopmap::testing::Revisit;

HaarSignature SignatureOf(const cv::Mat& bgr, int m = 60) {
  HaarOptions options;
  options.coefficients_per_channel = m;
  absl::StatusOr<HaarSignature> signature = ComputeHaarSignature(bgr, options);
  EXPECT_TRUE(signature.ok()) << signature.status();
  return signature.ok() ? *signature : HaarSignature{};
}

// Grey (B = G = R) 128x128 image, `a` where (row even) != (column in the left
// half), `b` elsewhere: a column step times a row alternation.
cv::Mat SeparableTestPattern(int width, uchar a, uchar b) {
  cv::Mat image(128, width, CV_8UC3);
  for (int i = 0; i < 128; ++i) {
    for (int j = 0; j < width; ++j) {
      const uchar v = ((i % 2 == 0) != (j < width / 2)) ? a : b;
      image.at<cv::Vec3b>(i, j) = cv::Vec3b(v, v, v);
    }
  }
  return image;
}

TEST(HaarSignatureTest, KeepsMCoefficientsPerChannelSortedAndWithoutDc) {
  const HaarSignature s = SignatureOf(MakeSyntheticScene(1), 60);
  for (int c = 0; c < 3; ++c) {
    ASSERT_EQ(s.coefficients[c].size(), 60u) << "channel " << c;
    EXPECT_TRUE(std::is_sorted(s.coefficients[c].begin(), s.coefficients[c].end()));
    EXPECT_EQ(std::count(s.coefficients[c].begin(), s.coefficients[c].end(), 0), 0);
  }
  EXPECT_TRUE(ValidateHaarSignature(s).ok());
  EXPECT_EQ(SignatureOf(MakeSyntheticScene(1), 40).coefficients[0].size(), 40u);
}

TEST(HaarSignatureTest, AverageIsTheYiqMeanInUnitRange) {
  // B=40, G=120, R=200 everywhere: a flat image has no detail at all.
  const cv::Mat flat(90, 70, CV_8UC3, cv::Scalar(40, 120, 200));
  const HaarSignature s = SignatureOf(flat);
  const double r = 200 / 255.0, g = 120 / 255.0, b = 40 / 255.0;
  EXPECT_NEAR(s.average[kHaarY], 0.299 * r + 0.587 * g + 0.114 * b, 1e-6);
  EXPECT_NEAR(s.average[kHaarI], 0.596 * r - 0.275 * g - 0.321 * b, 1e-6);
  EXPECT_NEAR(s.average[kHaarQ], 0.212 * r - 0.523 * g + 0.311 * b, 1e-6);
  for (int c = 0; c < 3; ++c) EXPECT_TRUE(s.coefficients[c].empty()) << "channel " << c;
}

TEST(HaarSignatureTest, UsesTheStandardDecomposition) {
  // For a separable row-alternation x column-step pattern the standard
  // decomposition puts all detail at column 1 (coarsest column detail) and rows
  // 64..127 (finest row detail). The non-standard one never mixes levels.
  const HaarSignature s = SignatureOf(SeparableTestPattern(128, 200, 50), 60);
  ASSERT_EQ(s.coefficients[kHaarY].size(), 60u);
  for (const int32_t k : s.coefficients[kHaarY]) {
    const int32_t index = std::abs(k);
    EXPECT_EQ(index % 128, 1) << k;
    EXPECT_GE(index / 128, 64) << k;
  }
  // Ties among the 64 equal coefficients go to the smaller index: rows 64..123.
  EXPECT_EQ(std::abs(s.coefficients[kHaarY].front()) / 128 +
                std::abs(s.coefficients[kHaarY].back()) / 128,
            64 + 123);
  // Grey image: I and Q are exactly zero up to rounding, which is not kept.
  EXPECT_TRUE(s.coefficients[kHaarI].empty());
  EXPECT_TRUE(s.coefficients[kHaarQ].empty());
}

TEST(HaarSignatureTest, ResizeIgnoresAspectRatio) {
  // Twice as wide, same pattern stretched: area resampling restores the square.
  EXPECT_EQ(SignatureOf(SeparableTestPattern(256, 180, 30)),
            SignatureOf(SeparableTestPattern(128, 180, 30)));
}

TEST(HaarSignatureTest, SelfMatchScoresMinusTheSumOfTheQuerysWeights) {
  for (const HaarWeightSet set : {HaarWeightSet::kScanned, HaarWeightSet::kPainted}) {
    const HaarSignature s = SignatureOf(MakeSyntheticScene(3));
    double expected = 0.0;
    for (int c = 0; c < 3; ++c) {
      for (const int32_t k : s.coefficients[c]) expected -= HaarWeight(set, c, HaarBin(k));
    }
    EXPECT_LT(expected, -10.0);  // 180 coefficients of weight >= 0.07 each.
    EXPECT_NEAR(HaarScore(s, s, set), expected, 1e-9);
    EXPECT_EQ(HaarScore(s, s, set), HaarBestPossibleScore(s, set));
  }
}

TEST(HaarSignatureTest, ScoreFollowsTheFormulaOnAHandBuiltPair) {
  HaarSignature query, target;
  query.average = {0.5, 0.1, -0.1};
  target.average = {0.4, 0.0, 0.1};
  // (0,1) bin 1 matches with the same sign; (1,2) = 130 bin 2 has opposite
  // signs; (7,3) = 899 bin 5 matches; the target's extra 5 is not in the query.
  query.coefficients[kHaarY] = {-130, 1, 899};
  target.coefficients[kHaarY] = {1, 5, 130, 899};
  query.coefficients[kHaarQ] = {-2};  // (0,2) bin 2, matched.
  target.coefficients[kHaarQ] = {-2};
  const double expected = 5.00 * 0.1 + 19.21 * 0.1 + 34.37 * 0.2 - 0.83 - 0.30 - 0.45;
  EXPECT_NEAR(HaarScore(query, target, HaarWeightSet::kScanned), expected, 1e-12);
  // Asymmetric: from the target's side, 5 and 130 count for nothing extra.
  EXPECT_NEAR(HaarScore(target, query, HaarWeightSet::kScanned), expected, 1e-12);
  target.coefficients[kHaarY] = {-130, 1, 5, 899};
  EXPECT_NEAR(HaarScore(query, target, HaarWeightSet::kScanned), expected - 1.01, 1e-12);
  EXPECT_NEAR(HaarScore(target, query, HaarWeightSet::kScanned), expected - 1.01, 1e-12);
}

TEST(HaarSignatureTest, BinIsMinOfMaxRowColumnAndFive) {
  EXPECT_EQ(HaarBin(1), 1);
  EXPECT_EQ(HaarBin(-128), 1);
  EXPECT_EQ(HaarBin(129), 1);
  EXPECT_EQ(HaarBin(4 * 128 + 2), 4);
  EXPECT_EQ(HaarBin(-(2 * 128 + 4)), 4);
  EXPECT_EQ(HaarBin(5), 5);
  EXPECT_EQ(HaarBin(127 * 128 + 127), 5);
}

TEST(HaarSignatureTest, MinimumPossibleScoreMatchesTheCalibrationNote) {
  EXPECT_NEAR(HaarMinimumPossibleScore(60, HaarWeightSet::kScanned), -60.83, 1e-9);
  EXPECT_NEAR(HaarMinimumPossibleScore(40, HaarWeightSet::kScanned), -46.63, 1e-9);
  EXPECT_NEAR(HaarMinimumPossibleScore(60, HaarWeightSet::kPainted), -57.91, 1e-9);
  EXPECT_NEAR(HaarMinimumPossibleScore(40, HaarWeightSet::kPainted), -42.51, 1e-9);
  const HaarSignature s = SignatureOf(MakeSyntheticScene(4));
  EXPECT_GE(HaarBestPossibleScore(s, HaarWeightSet::kScanned),
            HaarMinimumPossibleScore(60, HaarWeightSet::kScanned));
}

TEST(HaarSignatureTest, AnImageMatchesItselfBestAndUnrelatedScenesScoreWorse) {
  constexpr int kScenes = 24;
  std::vector<HaarSignature> signatures;
  for (int i = 0; i < kScenes; ++i) signatures.push_back(SignatureOf(MakeSyntheticScene(100 + i)));
  for (int i = 0; i < kScenes; ++i) {
    const double self = HaarScore(signatures[i], signatures[i], HaarWeightSet::kScanned);
    for (int j = 0; j < kScenes; ++j) {
      if (j == i) continue;
      // Unrelated scenes share only a few coarse coefficients: far from self.
      EXPECT_GT(HaarScore(signatures[i], signatures[j], HaarWeightSet::kScanned), self + 5.0)
          << "query " << i << " target " << j;
    }
  }
}

TEST(HaarSignatureTest, ARevisitedSceneMatchesItsOriginalBest) {
  constexpr int kScenes = 24;
  std::vector<HaarSignature> originals;
  for (int i = 0; i < kScenes; ++i) originals.push_back(SignatureOf(MakeSyntheticScene(200 + i)));
  for (int i = 0; i < kScenes; ++i) {
    const HaarSignature revisit = SignatureOf(Revisit(MakeSyntheticScene(200 + i), i));
    const double same = HaarScore(revisit, originals[i], HaarWeightSet::kScanned);
    for (int j = 0; j < kScenes; ++j) {
      if (j == i) continue;
      EXPECT_LT(same, HaarScore(revisit, originals[j], HaarWeightSet::kScanned))
          << "revisit of " << i << " prefers " << j;
    }
  }
}

TEST(HaarSignatureTest, RejectsInvalidOptionsAndImages) {
  HaarOptions options;
  options.coefficients_per_channel = 0;
  EXPECT_EQ(options.Validate().code(), absl::StatusCode::kInvalidArgument);
  options.coefficients_per_channel = 16384;
  EXPECT_EQ(options.Validate().code(), absl::StatusCode::kInvalidArgument);
  options.coefficients_per_channel = 16383;
  EXPECT_TRUE(options.Validate().ok());

  EXPECT_EQ(ComputeHaarSignature(cv::Mat(), HaarOptions{}).status().code(),
            absl::StatusCode::kInvalidArgument);
  const absl::Status grey =
      ComputeHaarSignature(cv::Mat(10, 10, CV_8UC1, cv::Scalar(3)), HaarOptions{}).status();
  EXPECT_EQ(grey.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(grey.message().find("CV_8UC3"), std::string_view::npos) << grey;
}

TEST(HaarSignatureTest, EncodeDecodeRoundTrips) {
  for (int seed = 0; seed < 8; ++seed) {
    const HaarSignature s = SignatureOf(MakeSyntheticScene(300 + seed));
    const std::string bytes = EncodeHaarSignature(s);
    EXPECT_EQ(bytes.size(), 391u);
    absl::StatusOr<HaarSignature> decoded = DecodeHaarSignature(bytes);
    ASSERT_TRUE(decoded.ok()) << decoded.status();
    EXPECT_EQ(*decoded, s);
  }
  const HaarSignature flat = SignatureOf(cv::Mat(8, 8, CV_8UC3, cv::Scalar(1, 2, 3)));
  absl::StatusOr<HaarSignature> decoded = DecodeHaarSignature(EncodeHaarSignature(flat));
  ASSERT_TRUE(decoded.ok()) << decoded.status();
  EXPECT_EQ(*decoded, flat);
}

TEST(HaarSignatureTest, DecodeRejectsCorruptInputAsDataLoss) {
  const std::string good = EncodeHaarSignature(SignatureOf(MakeSyntheticScene(9)));
  const auto expect_data_loss = [](const std::string& bytes, std::string_view what) {
    const absl::Status status = DecodeHaarSignature(bytes).status();
    EXPECT_EQ(status.code(), absl::StatusCode::kDataLoss) << what << ": " << status;
  };
  expect_data_loss("", "empty");
  for (size_t n = 1; n < good.size(); ++n) expect_data_loss(good.substr(0, n), "truncated");
  expect_data_loss(good + '\0', "trailing byte");

  std::string bad = good;
  bad[0] = 2;
  expect_data_loss(bad, "unknown version");

  bad = good;  // Y average := NaN.
  const uint64_t nan_bits = std::bit_cast<uint64_t>(std::numeric_limits<double>::quiet_NaN());
  for (int b = 0; b < 8; ++b) bad[1 + b] = static_cast<char>(nan_bits >> (8 * b));
  expect_data_loss(bad, "NaN average");

  const size_t first_y = 1 + 24 + 2;  // Version, averages, Y count.
  bad = good;
  bad[first_y] = 0x00;  // Index 0x4000 = 16384, outside the 128x128 grid.
  bad[first_y + 1] = 0x40;
  expect_data_loss(bad, "index out of range");

  bad = good;
  bad[first_y] = bad[first_y + 1] = 0;  // Index 0 is the DC.
  expect_data_loss(bad, "DC index");

  bad = good;  // Swap the first two Y indices: no longer ascending.
  std::swap(bad[first_y], bad[first_y + 2]);
  std::swap(bad[first_y + 1], bad[first_y + 3]);
  expect_data_loss(bad, "unsorted");

  bad = good;  // Y count one larger than the data.
  bad[1 + 24] = static_cast<char>(61);
  expect_data_loss(bad, "count too large");
}

TEST(HaarSignatureTest, DecodeNeverAcceptsAnInvalidSignature) {
  // Random single-byte corruptions either fail as DATA_LOSS or decode to a
  // signature that satisfies every invariant.
  const std::string good = EncodeHaarSignature(SignatureOf(MakeSyntheticScene(10)));
  cv::RNG rng(42);
  int rejected = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    std::string bytes = good;
    bytes[rng.uniform(0, static_cast<int>(bytes.size()))] = static_cast<char>(rng.uniform(0, 256));
    absl::StatusOr<HaarSignature> decoded = DecodeHaarSignature(bytes);
    if (decoded.ok()) {
      EXPECT_TRUE(ValidateHaarSignature(*decoded).ok());
    } else {
      EXPECT_EQ(decoded.status().code(), absl::StatusCode::kDataLoss);
      ++rejected;
    }
  }
  EXPECT_GT(rejected, 100);
}

// ---------------------------------------------------------------------------
// Real images: the RTAB-Map loop-closure sample sequence (LOOPMAP_DATA).

absl::StatusOr<std::vector<std::filesystem::path>> RealImagePaths() {
  const absl::StatusOr<std::filesystem::path> dir =
      testing::RealDataPath("images/rtabmap-samples-lcd/images");
  if (!dir.ok()) return dir.status();
  std::vector<std::filesystem::path> paths;
  std::error_code error;
  for (const auto& entry : std::filesystem::directory_iterator(*dir, error)) {
    if (entry.path().extension() == ".jpg") paths.push_back(entry.path());
  }
  // Numeric order (1.jpg, 2.jpg, ..., 84.jpg) is the capture order.
  std::sort(paths.begin(), paths.end(), [](const auto& a, const auto& b) {
    return std::stoi(a.stem().string()) < std::stoi(b.stem().string());
  });
  return paths;
}

TEST(HaarSignatureRealDataTest, EachImageScoresItselfBestOverTheSet) {
  const absl::StatusOr<std::vector<std::filesystem::path>> found = RealImagePaths();
  ASSERT_TRUE(found.ok()) << found.status();
  const std::vector<std::filesystem::path>& paths = *found;
  ASSERT_FALSE(paths.empty()) << "no *.jpg in LOOPMAP_DATA/images/rtabmap-samples-lcd/images";
  std::vector<HaarSignature> signatures;
  for (const auto& path : paths) {
    std::ifstream file(path, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(file)),
                            std::istreambuf_iterator<char>());
    absl::StatusOr<cv::Mat> image = DecodeImage(bytes, ImageDecodeOptions{});
    ASSERT_TRUE(image.ok()) << path << ": " << image.status();
    signatures.push_back(SignatureOf(*image));
  }
  double self_sum = 0.0, best_other_sum = 0.0, ratio_max = -1e9;
  for (size_t i = 0; i < signatures.size(); ++i) {
    const double self = HaarScore(signatures[i], signatures[i], HaarWeightSet::kScanned);
    double best_other = std::numeric_limits<double>::infinity();
    for (size_t j = 0; j < signatures.size(); ++j) {
      if (j == i) continue;
      const double other = HaarScore(signatures[i], signatures[j], HaarWeightSet::kScanned);
      EXPECT_LT(self, other) << paths[i].filename() << " vs " << paths[j].filename();
      best_other = std::min(best_other, other);
    }
    self_sum += self;
    best_other_sum += best_other;
    ratio_max = std::max(ratio_max, best_other / self);
  }
  const double n = static_cast<double>(signatures.size());
  std::cout << "[ real ] " << signatures.size() << " images: mean self score " << self_sum / n
            << ", mean best non-self score " << best_other_sum / n
            << ", max best-non-self/self ratio " << ratio_max << "\n";
}

}  // namespace
}  // namespace loopmap
