// BowIndex query latency at 1k, 10k and 100k nodes, inverted index vs brute
// force, and memory per node. Prints Google Benchmark JSON by default
// (--benchmark_format=json); counters: nodes, bytes_per_node. Bags: the
// synthetic workload of bow_workload.h (statistics of the real RTAB-Map
// samples), seed 7.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "bench/bow_workload.h"
#include "benchmark/benchmark.h"
#include "core/appearance/bow/bow_bag.h"
#include "core/appearance/bow/bow_index.h"
#include "core/appearance/bow/bow_vocabulary.h"
#include "core/verification/image_features.h"
#include "opencv2/imgcodecs.hpp"
#include "tools/flags.h"

namespace loopmap {
namespace {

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
  const std::string dir = RtabmapImageDir().value() + "/images/";  // Checked in main.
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
  CLI::App app(
      "Bag-of-words index query at 1k/10k/100k nodes against brute force (Google "
      "Benchmark)",
      "bow_bench");
  app.footer(loopmap::kGoogleBenchmarkFooter);
  loopmap::BenchmarkFlagSplit split = loopmap::SplitBenchmarkFlags(argc, argv);
  if (std::optional<int> exit_code =
          loopmap::ParseFlags(app, static_cast<int>(split.ours.size()), split.ours.data())) {
    return *exit_code;
  }
  if (const absl::StatusOr<std::string> dir = loopmap::RtabmapImageDir(); !dir.ok()) {
    std::fprintf(stderr, "bow_bench: %s\n", dir.status().ToString().c_str());
    return 1;
  }
  std::vector<char*>& args = split.benchmark;
  std::string format = "--benchmark_format=json";
  bool has_format = false;
  for (size_t i = 1; i < args.size(); ++i)
    has_format |= std::string(args[i]).rfind("--benchmark_format", 0) == 0;
  if (!has_format) args.push_back(format.data());
  int n = static_cast<int>(args.size());
  benchmark::Initialize(&n, args.data());
  if (benchmark::ReportUnrecognizedArguments(n, args.data())) return 2;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
