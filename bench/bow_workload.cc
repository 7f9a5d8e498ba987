#include "bench/bow_workload.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "core/verification/image_features.h"
#include "opencv2/imgcodecs.hpp"
#include "tests/testing/real_data.h"

namespace loopmap {
namespace {

RealStatistics MeasureRealStatistics() {
  RealStatistics stats;
  const absl::StatusOr<std::string> root = RtabmapImageDir();
  if (!root.ok()) {
    std::fprintf(stderr, "bow workload: %s\n", root.status().ToString().c_str());
    std::exit(1);
  }
  const std::string dir = *root + "/images/";
  BowVocabulary vocabulary;
  size_t descriptors = 0, half_descriptors = 0, half_words = 0;
  for (int n = 1; std::filesystem::exists(dir + std::to_string(n) + ".jpg"); ++n) {
    const cv::Mat bgr = cv::imread(dir + std::to_string(n) + ".jpg", cv::IMREAD_COLOR);
    auto features = ExtractFeatures(bgr, PerspectiveFeatureOptions());
    if (!features.ok()) continue;
    if (!vocabulary.QuantizeAndGrow(features->descriptors).ok()) continue;
    stats.bag_sizes.push_back(features->descriptors.rows);
    descriptors += features->descriptors.rows;
    if (n == 42) half_descriptors = descriptors, half_words = vocabulary.size();
  }
  if (half_words > 0 && vocabulary.size() > half_words) {
    stats.heaps_beta = std::log(static_cast<double>(vocabulary.size()) / half_words) /
                       std::log(static_cast<double>(descriptors) / half_descriptors);
    stats.heaps_k =
        vocabulary.size() / std::pow(static_cast<double>(descriptors), stats.heaps_beta);
  } else {
    stats.bag_sizes = {500};
  }
  std::fprintf(stderr, "bow workload: real statistics: %zu images, Heaps k %.3f beta %.3f\n",
               stats.bag_sizes.size(), stats.heaps_k, stats.heaps_beta);
  return stats;
}

}  // namespace

absl::StatusOr<std::string> RtabmapImageDir() {
  absl::StatusOr<std::filesystem::path> dir = testing::RealDataPath("images/rtabmap-samples-lcd");
  if (!dir.ok()) return dir.status();
  return dir->string();
}

double RealStatistics::Vocabulary(double descriptors) const {
  return heaps_k * std::pow(descriptors, heaps_beta);
}

const RealStatistics& Statistics() {
  static const RealStatistics* stats = new RealStatistics(MeasureRealStatistics());
  return *stats;
}

BowBag BagGenerator::Next(bool grow) {
  const RealStatistics& stats = Statistics();
  const int size = stats.bag_sizes[rng_() % stats.bag_sizes.size()];
  std::vector<BowWordId> words;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double p_new =
      grow ? (stats.Vocabulary(descriptors_ + size) - stats.Vocabulary(descriptors_)) / size
           : stats.Vocabulary(descriptors_ + size) / (descriptors_ + size);
  if (grow) descriptors_ += size;
  for (int i = 0; i < size; ++i) {
    BowWordId w;
    if (occurrences_.empty() || u(rng_) < p_new) {
      w = grow ? next_word_++ : kNoBowWord;
    } else {
      w = occurrences_[rng_() % occurrences_.size()];
    }
    if (w == kNoBowWord) continue;
    words.push_back(w);
  }
  if (grow) occurrences_.insert(occurrences_.end(), words.begin(), words.end());
  return MakeBowBag(words);
}

}  // namespace loopmap
