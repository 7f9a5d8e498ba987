// BowIndex query latency at 1k, 10k and 100k nodes, inverted index vs brute
// force, and memory per node. Prints Google Benchmark JSON by default
// (--benchmark_format=json); counters: nodes, bytes_per_node.
//
// Synthetic bags follow the statistics of the real RTAB-Map samples
// (LOOPMAP_DATA/images/rtabmap-samples-lcd): ORB features are extracted from
// the 84 images and quantized by a vocabulary grown from them; each synthetic
// node then takes a real bag size, and each of its words is, with the
// probability of a never-seen word, a fresh word, otherwise a copy of a uniformly
// chosen earlier occurrence (preferential attachment reproduces the real
// document-frequency tail). The fresh-word rate follows Heaps' law fitted on
// the real sequence, so the vocabulary keeps growing, ever more slowly. Without the data a fixed
// Zipf-like model is used. Seeded (std::mt19937, seed 7), so runs are comparable.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "benchmark/benchmark.h"
#include "core/appearance/bow/bow_bag.h"
#include "core/appearance/bow/bow_index.h"
#include "core/appearance/bow/bow_vocabulary.h"
#include "core/verification/image_features.h"
#include "opencv2/imgcodecs.hpp"

namespace loopmap {
namespace {

// Heaps' law V(D) = k * D^beta for the vocabulary size after D descriptors,
// fitted on the real sequence's first and second halves.
struct RealStatistics {
  std::vector<int> bag_sizes;  // Descriptors per image.
  double heaps_k = 2.0;
  double heaps_beta = 0.8;
  double Vocabulary(double descriptors) const {
    return heaps_k * std::pow(descriptors, heaps_beta);
  }
};

RealStatistics MeasureRealStatistics() {
  RealStatistics stats;
  const char* data = std::getenv("LOOPMAP_DATA");
  const std::string dir =
      std::string(data ? data : "/work/shared/data") + "/images/rtabmap-samples-lcd/images/";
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
  std::fprintf(stderr, "bow_bench: real statistics: %zu images, Heaps k %.3f beta %.3f\n",
               stats.bag_sizes.size(), stats.heaps_k, stats.heaps_beta);
  return stats;
}

const RealStatistics& Statistics() {
  static const RealStatistics* stats = new RealStatistics(MeasureRealStatistics());
  return *stats;
}

class BagGenerator {
 public:
  explicit BagGenerator(uint32_t seed) : rng_(seed) {}
  BowBag Next(bool grow) {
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

 private:
  std::mt19937 rng_;
  std::vector<BowWordId> occurrences_;
  BowWordId next_word_ = 0;
  double descriptors_ = 0.0;
};

struct Fixture {
  std::unique_ptr<BowIndex> index;
  std::vector<BowBag> queries;
};

Fixture& FixtureFor(int nodes) {
  static std::map<int, Fixture>* fixtures = new std::map<int, Fixture>();
  auto it = fixtures->find(nodes);
  if (it != fixtures->end()) return it->second;
  Fixture f;
  f.index = std::make_unique<BowIndex>();
  BagGenerator generator(7);
  for (int n = 0; n < nodes; ++n) f.index->Add(NodeId(n), generator.Next(/*grow=*/true));
  for (int q = 0; q < 64; ++q) f.queries.push_back(generator.Next(/*grow=*/false));
  return fixtures->emplace(nodes, std::move(f)).first->second;
}

template <bool kBruteForce>
void BM_BowQuery(benchmark::State& state) {
  const int nodes = static_cast<int>(state.range(0));
  Fixture& f = FixtureFor(nodes);
  size_t q = 0;
  const auto keep = [nodes](NodeId id) { return id.value() < nodes - 3; };
  for (auto _ : state) {
    const BowBag& query = f.queries[q++ % f.queries.size()];
    auto result =
        kBruteForce ? f.index->BruteForceQuery(query, 5, keep) : f.index->Query(query, 5, keep);
    benchmark::DoNotOptimize(result);
  }
  state.counters["nodes"] = nodes;
  state.counters["bytes_per_node"] = static_cast<double>(f.index->MemoryBytes()) / nodes;
  state.counters["mean_bag_entries"] = [&] {
    double sum = 0;
    for (const BowBag& b : f.queries) sum += b.entries.size();
    return sum / f.queries.size();
  }();
}

BENCHMARK_TEMPLATE(BM_BowQuery, false)
    ->Name("BowIndex/Query")
    ->Arg(1000)
    ->Arg(10000)
    ->Arg(100000)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_TEMPLATE(BM_BowQuery, true)
    ->Name("BowIndex/BruteForceQuery")
    ->Arg(1000)
    ->Arg(10000)
    ->Arg(100000)
    ->Unit(benchmark::kMillisecond);

// Vocabulary lookup of one real image's 500 descriptors against the vocabulary
// grown from all 84 images (the per-keyframe quantization cost).
void BM_VocabularyQuantize(benchmark::State& state) {
  const char* data = std::getenv("LOOPMAP_DATA");
  const std::string dir =
      std::string(data ? data : "/work/shared/data") + "/images/rtabmap-samples-lcd/images/";
  BowVocabulary vocabulary;
  cv::Mat query;
  for (int n = 1; std::filesystem::exists(dir + std::to_string(n) + ".jpg"); ++n) {
    auto features =
        ExtractFeatures(cv::imread(dir + std::to_string(n) + ".jpg"), PerspectiveFeatureOptions());
    if (!features.ok()) continue;
    (void)vocabulary.QuantizeAndGrow(features->descriptors);
    if (n == 42) query = features->descriptors;
  }
  if (query.empty()) {
    state.SkipWithError("RTAB-Map sample images not found (LOOPMAP_DATA)");
    return;
  }
  for (auto _ : state) benchmark::DoNotOptimize(vocabulary.Quantize(query));
  state.counters["words"] = vocabulary.size();
  state.counters["bytes_per_word"] =
      static_cast<double>(vocabulary.MemoryBytes()) / vocabulary.size();
}
BENCHMARK(BM_VocabularyQuantize)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace loopmap

int main(int argc, char** argv) {
  std::vector<char*> args(argv, argv + argc);
  std::string format = "--benchmark_format=json";
  bool has_format = false;
  for (int i = 1; i < argc; ++i)
    has_format |= std::string(argv[i]).rfind("--benchmark_format", 0) == 0;
  if (!has_format) args.push_back(format.data());
  int n = static_cast<int>(args.size());
  benchmark::Initialize(&n, args.data());
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
