// Query latency of HaarIndex (inverted lists) against its brute-force baseline
// at 1k, 10k and 100k nodes, in the same run. Prints JSON by default.
//
// Signatures are realistic rather than uniform random, because the cost of an
// inverted-list query is dominated by how popular the query's coefficients
// are: a pool is computed from real images (the RTAB-Map sample sequence under
// $LOOPMAP_DATA, required) and from synthetic scenes, and each indexed
// node is a pool signature with about a third of its coefficients replaced by
// coefficients of other pool signatures (so low frequencies stay as popular as
// in real images), a few signs flipped and its averages jittered.
//
//   haar_query_bench [--benchmark_format=console]
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <vector>

#include "benchmark/benchmark.h"
#include "core/appearance/haar_index.h"
#include "core/appearance/haar_signature.h"
#include "core/appearance/image_codec.h"
#include "core/appearance/testing/synthetic_scene.h"
#include "tests/testing/real_data.h"
#include "tools/flags.h"

namespace loopmap {
namespace {

constexpr size_t kTopK = 10;
constexpr int64_t kRecentExcluded = 50;  // The detector skips the newest nodes.
constexpr char kRealImages[] = "images/rtabmap-samples-lcd/images";  // Under LOOPMAP_DATA.

std::vector<HaarSignature> RealPool() {
  std::vector<HaarSignature> pool;
  const absl::StatusOr<std::filesystem::path> dir = testing::RealDataPath(kRealImages);
  if (!dir.ok()) return pool;  // main does not start without it.
  std::error_code error;
  std::vector<std::filesystem::path> paths;
  for (const auto& entry : std::filesystem::directory_iterator(*dir, error)) {
    if (entry.path().extension() == ".jpg") paths.push_back(entry.path());
  }
  std::sort(paths.begin(), paths.end());  // Deterministic pool order.
  for (const auto& path : paths) {
    std::ifstream file(path, std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(file)),
                            std::istreambuf_iterator<char>());
    absl::StatusOr<cv::Mat> image = DecodeImage(bytes, ImageDecodeOptions{});
    if (!image.ok()) continue;
    absl::StatusOr<HaarSignature> signature = ComputeHaarSignature(*image, HaarOptions{});
    if (signature.ok()) pool.push_back(*std::move(signature));
  }
  return pool;
}

// Pool kinds: 0 = real images (if any) plus 200 synthetic scenes; 1 = real
// images only, the harder case: one building's images share more coarse
// coefficients, so the query's inverted lists are longer.
enum PoolKind : int64_t { kMixedPool = 0, kRealPool = 1 };

const std::vector<HaarSignature>& Pool(int64_t kind) {
  static const auto* real = new std::vector<HaarSignature>(RealPool());
  static const std::vector<HaarSignature>* mixed = [] {
    auto* p = new std::vector<HaarSignature>(*real);
    for (uint64_t seed = 0; seed < 200; ++seed) {
      p->push_back(*ComputeHaarSignature(testing::MakeSyntheticScene(seed), HaarOptions{}));
    }
    return p;
  }();
  return kind == kRealPool ? *real : *mixed;
}

HaarSignature Perturb(const HaarSignature& base, const std::vector<HaarSignature>& pool,
                      std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  HaarSignature s;
  for (int c = 0; c < 3; ++c) {
    s.average[c] = std::clamp(base.average[c] + 0.03 * (u(rng) - 0.5), -1.0, 1.0);
    const size_t m = base.coefficients[c].size();
    std::set<int32_t> used;  // Absolute indices.
    std::vector<int32_t> coefs;
    for (const int32_t k : base.coefficients[c]) {
      if (u(rng) < 0.35) continue;
      const int32_t flipped = u(rng) < 0.05 ? -k : k;
      if (used.insert(std::abs(k)).second) coefs.push_back(flipped);
    }
    while (coefs.size() < m) {
      const auto& donor = pool[rng() % pool.size()].coefficients[c];
      if (donor.empty()) break;
      const int32_t k = donor[rng() % donor.size()];
      if (used.insert(std::abs(k)).second) coefs.push_back(k);
    }
    std::sort(coefs.begin(), coefs.end());
    s.coefficients[c] = std::move(coefs);
  }
  return s;
}

struct Fixture {
  HaarIndex index;
  std::vector<HaarSignature> queries;
};

const Fixture& FixtureFor(size_t n, int64_t pool_kind) {
  static auto* fixtures = new std::map<std::pair<size_t, int64_t>, std::unique_ptr<Fixture>>();
  auto& slot = (*fixtures)[{n, pool_kind}];
  if (slot == nullptr) {
    slot = std::make_unique<Fixture>();
    const auto& pool = Pool(pool_kind);
    std::mt19937_64 rng(n);
    for (size_t i = 0; i < n; ++i) {
      slot->index.Add(NodeId(static_cast<int64_t>(i)),
                      Perturb(pool[rng() % pool.size()], pool, rng));
    }
    // Queries: revisits of pool places, not themselves in the index.
    for (int q = 0; q < 64; ++q)
      slot->queries.push_back(Perturb(pool[rng() % pool.size()], pool, rng));
  }
  return *slot;
}

void BM_HaarIndexQuery(benchmark::State& state) {
  const size_t n = static_cast<size_t>(state.range(0));
  if (Pool(state.range(1)).empty()) {
    state.SkipWithError("no real images: set LOOPMAP_DATA");
    return;
  }
  const Fixture& fixture = FixtureFor(n, state.range(1));
  const int64_t newest_kept = static_cast<int64_t>(n) - kRecentExcluded;
  size_t q = 0;
  for (auto _ : state) {
    auto result = fixture.index.Query(fixture.queries[q++ % fixture.queries.size()], kTopK,
                                      [&](NodeId id) { return id.value() < newest_kept; });
    benchmark::DoNotOptimize(result);
  }
  state.counters["nodes"] = static_cast<double>(n);
  state.counters["bytes_per_node"] = static_cast<double>(fixture.index.MemoryBytes()) / n;
  state.counters["pool_size"] = static_cast<double>(Pool(state.range(1)).size());
}

void BM_HaarBruteForceQuery(benchmark::State& state) {
  const size_t n = static_cast<size_t>(state.range(0));
  if (Pool(state.range(1)).empty()) {
    state.SkipWithError("no real images: set LOOPMAP_DATA");
    return;
  }
  const Fixture& fixture = FixtureFor(n, state.range(1));
  const int64_t newest_kept = static_cast<int64_t>(n) - kRecentExcluded;
  size_t q = 0;
  for (auto _ : state) {
    auto result =
        fixture.index.BruteForceQuery(fixture.queries[q++ % fixture.queries.size()], kTopK,
                                      [&](NodeId id) { return id.value() < newest_kept; });
    benchmark::DoNotOptimize(result);
  }
  state.counters["nodes"] = static_cast<double>(n);
}

// Args: {nodes, pool kind}.
void Sizes(benchmark::internal::Benchmark* b) {
  for (const int64_t kind : {kMixedPool, kRealPool}) {
    for (const int64_t n : {1000, 10000, 100000}) b->Args({n, kind});
  }
  b->ArgNames({"nodes", "pool"})->Unit(benchmark::kMicrosecond);
}
BENCHMARK(BM_HaarIndexQuery)->Apply(Sizes);
BENCHMARK(BM_HaarBruteForceQuery)->Apply(Sizes);

}  // namespace
}  // namespace loopmap

int main(int argc, char** argv) {
  CLI::App app("Haar index query against brute force at 1k/10k/100k nodes (Google Benchmark)",
               "haar_query_bench");
  app.footer(loopmap::kGoogleBenchmarkFooter);
  loopmap::BenchmarkFlagSplit split = loopmap::SplitBenchmarkFlags(argc, argv);
  if (std::optional<int> exit_code =
          loopmap::ParseFlags(app, static_cast<int>(split.ours.size()), split.ours.data())) {
    return *exit_code;
  }
  if (const auto dir = loopmap::testing::RealDataPath(loopmap::kRealImages); !dir.ok()) {
    std::fprintf(stderr, "haar_query_bench: %s\n", dir.status().ToString().c_str());
    return 1;
  }
  // JSON unless the caller asks for another format.
  std::vector<char*>& args = split.benchmark;
  std::string json = "--benchmark_format=json";
  const bool has_format = std::any_of(args.begin(), args.end(), [](const char* a) {
    return std::string(a).rfind("--benchmark_format", 0) == 0;
  });
  if (!has_format) args.push_back(json.data());
  int args_count = static_cast<int>(args.size());
  benchmark::Initialize(&args_count, args.data());
  if (benchmark::ReportUnrecognizedArguments(args_count, args.data())) return 2;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
