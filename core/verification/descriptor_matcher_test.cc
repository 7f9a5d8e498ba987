#include "core/verification/descriptor_matcher.h"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "core/verification/testing/synthetic_panorama.h"
#include "gtest/gtest.h"
#include "opencv2/core.hpp"
#include "opencv2/features2d.hpp"
#include "opencv2/imgcodecs.hpp"
#include "tests/testing/real_data.h"

namespace loopmap {
namespace {

using ::loopmap::testing::SyntheticPanorama;

// Hand-made ORB features: row i of `bytes` filled with `bytes[i]`.
ImageFeatures Handmade(const std::vector<uint8_t>& bytes) {
  ImageFeatures f;
  f.image_width = 320;
  f.image_height = 64;
  f.descriptors = cv::Mat(static_cast<int>(bytes.size()), 32, CV_8U);
  for (size_t i = 0; i < bytes.size(); ++i) {
    f.keypoints.push_back({static_cast<float>(i), 10.0f, 0.0f, 0});
    f.descriptors.row(static_cast<int>(i)).setTo(cv::Scalar(bytes[i]));
  }
  return f;
}

TEST(DescriptorMatcherTest, SelfMatchIsIdentity) {
  FeatureOptions options;
  options.wrap_columns = true;
  const absl::StatusOr<ImageFeatures> f = ExtractFeatures(SyntheticPanorama(21), options);
  ASSERT_TRUE(f.ok());
  const absl::StatusOr<std::vector<FeatureMatch>> matches = MatchFeatures(*f, *f, MatchOptions{});
  ASSERT_TRUE(matches.ok()) << matches.status();
  EXPECT_GE(matches->size(), 0.9 * f->keypoints.size());
  for (const FeatureMatch& m : *matches) {
    EXPECT_EQ(m.query_index, m.candidate_index);
    EXPECT_EQ(m.distance, 0.0f);
  }
}

TEST(DescriptorMatcherTest, RatioTestDropsAmbiguousMatches) {
  // Query 0x0F is equidistant from the two 0x0F candidates: ambiguous.
  // Query 0xF0 is 0 bits from candidate 2 and 256 bits from the others.
  const ImageFeatures query = Handmade({0x0F, 0xF0});
  const ImageFeatures candidate = Handmade({0x0F, 0x0F, 0xF0});
  const absl::StatusOr<std::vector<FeatureMatch>> matches =
      MatchFeatures(query, candidate, MatchOptions{});
  ASSERT_TRUE(matches.ok()) << matches.status();
  ASSERT_EQ(matches->size(), 1u);
  EXPECT_EQ((*matches)[0], (FeatureMatch{1, 2, 0.0f}));
}

TEST(DescriptorMatcherTest, MutualCheckRemovesManyToOne) {
  // Both 0x01 and 0x03 queries are nearest to candidate 0x01; only the exact
  // one survives the mutual check.
  const ImageFeatures query = Handmade({0x03, 0x01});
  const ImageFeatures candidate = Handmade({0x01, 0xFF});
  MatchOptions options;
  absl::StatusOr<std::vector<FeatureMatch>> matches = MatchFeatures(query, candidate, options);
  ASSERT_TRUE(matches.ok());
  EXPECT_EQ(matches->size(), 2u);
  options.mutual_check = true;
  matches = MatchFeatures(query, candidate, options);
  ASSERT_TRUE(matches.ok());
  ASSERT_EQ(matches->size(), 1u);
  EXPECT_EQ((*matches)[0].query_index, 1);
  EXPECT_EQ((*matches)[0].candidate_index, 0);
}

// The popcount fast path for ORB must agree with OpenCV's brute-force
// Hamming matcher, pair for pair.
TEST(DescriptorMatcherTest, OrbMatchesAgreeWithOpenCvBruteForce) {
  cv::RNG rng(77);
  ImageFeatures query, candidate;
  for (ImageFeatures* f : {&query, &candidate}) {
    f->kind = DescriptorKind::kOrb;
    f->image_width = 320;
    f->image_height = 64;
  }
  query.descriptors.create(300, 32, CV_8U);
  rng.fill(query.descriptors, cv::RNG::UNIFORM, 0, 256);
  candidate.descriptors.create(280, 32, CV_8U);
  rng.fill(candidate.descriptors, cv::RNG::UNIFORM, 0, 256);
  // Half the candidates are noisy copies of query rows: real matches.
  for (int c = 0; c < 140; ++c) {
    query.descriptors.row(2 * c).copyTo(candidate.descriptors.row(c));
    for (int flip = 0; flip < 6; ++flip) {
      candidate.descriptors.at<uint8_t>(c, rng.uniform(0, 32)) ^= 1 << rng.uniform(0, 8);
    }
  }
  query.keypoints.assign(300, {});
  candidate.keypoints.assign(280, {});
  auto ours = MatchFeatures(query, candidate, {.ratio = 0.8});
  ASSERT_TRUE(ours.ok()) << ours.status();

  std::vector<std::vector<cv::DMatch>> knn;
  cv::BFMatcher(cv::NORM_HAMMING).knnMatch(query.descriptors, candidate.descriptors, knn, 2);
  std::set<std::pair<int, int>> expected;
  for (const auto& pair : knn) {
    if (pair.size() == 2 && pair[0].distance < 0.8f * pair[1].distance) {
      expected.insert({pair[0].queryIdx, pair[0].trainIdx});
    }
  }
  std::set<std::pair<int, int>> got;
  for (const FeatureMatch& m : *ours) got.insert({m.query_index, m.candidate_index});
  EXPECT_EQ(got, expected);
  EXPECT_GE(got.size(), 130u);
}

TEST(DescriptorMatcherTest, TooFewCandidatesGiveNoMatches) {
  const absl::StatusOr<std::vector<FeatureMatch>> matches =
      MatchFeatures(Handmade({1, 2}), Handmade({1}), MatchOptions{});
  ASSERT_TRUE(matches.ok());
  EXPECT_TRUE(matches->empty());
}

TEST(DescriptorMatcherTest, RejectsIncompatibleInputs) {
  ImageFeatures sift = Handmade({});
  sift.kind = DescriptorKind::kSift;
  EXPECT_EQ(MatchFeatures(Handmade({1, 2}), sift, MatchOptions{}).status().code(),
            absl::StatusCode::kInvalidArgument);
  ImageFeatures broken = Handmade({1, 2});
  broken.keypoints.pop_back();
  EXPECT_EQ(MatchFeatures(broken, Handmade({1, 2}), MatchOptions{}).status().code(),
            absl::StatusCode::kInvalidArgument);
  MatchOptions bad;
  bad.ratio = 1.5;
  EXPECT_EQ(MatchFeatures(Handmade({1, 2}), Handmade({1, 2}), bad).status().code(),
            absl::StatusCode::kInvalidArgument);
}

// Real images: RTAB-Map's 84-image loop-closure sample (512 x 384 corridor
// images, ground truth as "query matched" pairs, 1-based; see its README.txt).
class DescriptorMatcherRealDataTest : public ::testing::Test {
 protected:
  static constexpr int kImages = 84;

  void SetUp() override {
    const absl::StatusOr<std::filesystem::path> gt_path =
        testing::RealDataPath("images/rtabmap-samples-lcd/gt_pairs_DERIVED.txt");
    ASSERT_TRUE(gt_path.ok()) << gt_path.status();
    root_ = gt_path->parent_path();
    std::ifstream gt(root_ / "gt_pairs_DERIVED.txt");
    for (std::string line; std::getline(gt, line);) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream fields(line);
      int query = 0, match = 0;
      if (fields >> query >> match) loops_.insert({query, match});
    }
    ASSERT_EQ(loops_.size(), 228u) << "README.txt promises 228 ground-truth pairs";
    // Non-loop pairs: seeded, not in the ground truth, and more than 5 frames
    // apart (consecutive frames overlap without being loop closures).
    std::mt19937 rng(7);
    while (non_loops_.size() < loops_.size()) {
      const int a = 1 + static_cast<int>(rng() % kImages);
      const int b = 1 + static_cast<int>(rng() % kImages);
      const std::pair<int, int> pair{std::max(a, b), std::min(a, b)};
      if (std::abs(a - b) <= 5 || loops_.count(pair)) continue;
      non_loops_.insert(pair);
    }
    for (int i = 1; i <= kImages; ++i) {
      images_.push_back(cv::imread((root_ / "images" / (std::to_string(i) + ".jpg")).string()));
      ASSERT_FALSE(images_.back().empty()) << "image " << i;
    }
  }

  struct Means {
    double loop = 0.0, non_loop = 0.0;
  };

  // Mean ratio-test match counts over loop and non-loop pairs.
  Means MeanMatches(const FeatureOptions& feature_options, const char* label) {
    std::vector<ImageFeatures> features(kImages + 1);
    double extract_ms = 0.0;
    size_t total_keypoints = 0;
    for (int i = 1; i <= kImages; ++i) {
      const auto start = std::chrono::steady_clock::now();
      absl::StatusOr<ImageFeatures> f = ExtractFeatures(images_[i - 1], feature_options);
      extract_ms += MillisecondsSince(start);
      EXPECT_TRUE(f.ok()) << "image " << i << ": " << f.status();
      if (!f.ok()) return {};
      total_keypoints += f->keypoints.size();
      features[i] = *std::move(f);
    }
    double match_ms = 0.0;
    auto mean = [&](const std::set<std::pair<int, int>>& pairs) {
      double sum = 0.0;
      for (const auto& [a, b] : pairs) {
        const auto start = std::chrono::steady_clock::now();
        absl::StatusOr<std::vector<FeatureMatch>> m =
            MatchFeatures(features[a], features[b], MatchOptions{});
        match_ms += MillisecondsSince(start);
        EXPECT_TRUE(m.ok()) << m.status();
        if (m.ok()) sum += static_cast<double>(m->size());
      }
      return sum / static_cast<double>(pairs.size());
    };
    Means means;
    means.loop = mean(loops_);
    means.non_loop = mean(non_loops_);
    std::printf(
        "rtabmap-samples-lcd %dx%d, %s ORB: %.1f features/image, %.2f ms/extraction, "
        "%.2f ms/match; mean ratio-test matches: %.1f on %zu loop pairs, %.1f on %zu "
        "non-loop pairs\n",
        images_[0].cols, images_[0].rows, label, static_cast<double>(total_keypoints) / kImages,
        extract_ms / kImages, match_ms / static_cast<double>(loops_.size() + non_loops_.size()),
        means.loop, loops_.size(), means.non_loop, non_loops_.size());
    return means;
  }

  static double MillisecondsSince(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
        .count();
  }

  std::filesystem::path root_;
  std::set<std::pair<int, int>> loops_, non_loops_;
  std::vector<cv::Mat> images_;
};

TEST_F(DescriptorMatcherRealDataTest, LoopPairsGetMoreMatchesThanNonLoopPairs) {
  const Means perspective = MeanMatches(PerspectiveFeatureOptions(), "perspective-tuned");
  EXPECT_GT(perspective.loop, 20.0);
  EXPECT_GT(perspective.loop, 3.0 * perspective.non_loop);  // Measured ~4.9x.
  // The small-panorama tuning separates less on these larger images.
  const Means panorama = MeanMatches(FeatureOptions{}, "panorama-tuned");
  EXPECT_GT(panorama.loop, 1.4 * panorama.non_loop);  // Measured ~1.8x.
}

}  // namespace
}  // namespace loopmap
