// One camera keyframe's detection + verification (DetectBow: BoW retrieval of
// the top 5, ratio-test matching and fundamental-matrix RANSAC on each, the
// server's ranking) at 1k, 10k and 100k nodes, p50 / p99 over the queries,
// beside the same verification after brute-force retrieval in the same run.
// Then the cost of quantizing one real image into words as the vocabulary
// grows, with the exact and the cell lookup (bow_vocabulary.h), the part of a
// keyframe's insert that grows with the map. Prints one
// JSON object; progress on stderr.
//
// Workload: the index holds synthetic bags (bow_workload.h: the real
// samples' bag sizes and word statistics); node n's stored features are the
// real ORB features of sample image n % 84, a query's those of another
// sample, so RANSAC runs on real features, on related and unrelated pairs
// alike. Every node sits at the query's estimate, so no candidate is gated
// out and all 5 are verified (the worst case). Seeded.
//   camera_detection_bench [--queries N] [--svg PATH]   (default
//   camera_detection_bench.svg: both curves, log-log)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "base/json_number.h"
#include "bench/bow_workload.h"
#include "bench/log_log_svg.h"
#include "bench/percentile.h"
#include "core/appearance/bow/bow_index.h"
#include "core/detection/bow_detector.h"
#include "core/graph/pose_graph.h"
#include "core/verification/image_features.h"
#include "core/verification/perspective_verifier.h"
#include "opencv2/imgcodecs.hpp"
#include "tools/flags.h"

namespace loopmap {
namespace {

using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

struct Percentiles {
  double p50 = 0, p99 = 0, mean = 0;
};

Percentiles Summarise(std::vector<double> ms) {
  Percentiles p;
  if (ms.empty()) return p;
  p.p50 = Percentile(ms, 0.50);
  p.p99 = Percentile(ms, 0.99);
  for (double m : ms) p.mean += m / static_cast<double>(ms.size());
  return p;
}

nlohmann::ordered_json Json(const Percentiles& p) {
  return {{"p50_ms", JsonNumber(p.p50)},
          {"p99_ms", JsonNumber(p.p99)},
          {"mean_ms", JsonNumber(p.mean)}};
}

std::vector<ImageFeatures> SampleFeatures(const std::string& root) {
  std::vector<ImageFeatures> out;
  const std::string dir = root + "/images/";
  for (int n = 1; std::filesystem::exists(dir + std::to_string(n) + ".jpg"); ++n) {
    auto features = ExtractFeatures(cv::imread(dir + std::to_string(n) + ".jpg", cv::IMREAD_COLOR),
                                    PerspectiveFeatureOptions());
    if (features.ok()) out.push_back(*std::move(features));
  }
  return out;
}

// One map size's numbers, as JSON and for the chart.
struct SizeResult {
  int nodes = 0;
  Percentiles detect, retrieval, brute;
  nlohmann::ordered_json json;
};

SizeResult RunAtSize(int nodes, int queries, const std::vector<ImageFeatures>& samples) {
  std::fprintf(stderr, "camera_detection_bench: %d nodes: building the index...\n", nodes);
  BowIndex index;
  PoseGraph graph;
  BagGenerator generator(7);
  double words = 0;
  for (int n = 0; n < nodes; ++n) {
    const BowBag bag = generator.Next(/*grow=*/true);
    words += static_cast<double>(bag.entries.size());
    index.Add(NodeId(n), bag);
    graph.nodes.push_back({NodeId(n), Pose2{}, 0.0});
  }
  const BowDetectorOptions options;
  const auto features = [&](NodeId id) -> const ImageFeatures* {
    return &samples[static_cast<size_t>(id.value()) % samples.size()];
  };
  const auto eligible = [nodes](NodeId id) { return id.value() < nodes - 3; };
  const BowMapView map{index, graph, features, eligible};

  std::vector<double> detect_ms, retrieval_ms, brute_ms;
  int accepted = 0;
  // Brute force scans every node: fewer queries at the sizes where it is slow.
  const int brute_queries = std::max(5, std::min(queries, 2'000'000 / nodes));
  for (int q = 0; q < queries; ++q) {
    const BowBag bag = generator.Next(/*grow=*/false);
    const ImageFeatures& query_features = samples[static_cast<size_t>(q * 37) % samples.size()];
    const BowQuery query{NodeId(nodes), Pose2{}, 0.0, &bag, &query_features};

    Clock::time_point start = Clock::now();
    const Detection detection = DetectBow(query, map, options);
    detect_ms.push_back(MsSince(start));
    accepted += detection.accepted.has_value();

    start = Clock::now();
    const auto ranked = index.Query(bag, static_cast<size_t>(options.top_k), eligible);
    retrieval_ms.push_back(MsSince(start));

    if (q >= brute_queries) continue;
    // The baseline: the same verification after a brute-force scan.
    start = Clock::now();
    const auto scanned = index.BruteForceQuery(bag, static_cast<size_t>(options.top_k), eligible);
    for (const auto& candidate : scanned) {
      (void)VerifyPerspective(query_features, *features(candidate.id), options.verifier);
    }
    brute_ms.push_back(MsSince(start));
  }
  std::fprintf(stderr, "camera_detection_bench: %d nodes: p50 %.2f ms\n", nodes,
               Summarise(detect_ms).p50);
  SizeResult result{nodes, Summarise(detect_ms), Summarise(retrieval_ms), Summarise(brute_ms), {}};
  result.json = {{"nodes", nodes},
                 {"queries", queries},
                 {"mean_bag_words", JsonNumber(words / nodes)},
                 {"bytes_per_node", JsonNumber(static_cast<double>(index.MemoryBytes()) / nodes)},
                 {"vocabulary_words_by_heaps_law", JsonNumber(Statistics().Vocabulary(words))},
                 {"accepted_fraction", JsonNumber(static_cast<double>(accepted) / queries)},
                 {"detect_and_verify", Json(result.detect)},
                 {"retrieval_only", Json(result.retrieval)},
                 {"brute_force_retrieval_and_verify", Json(result.brute)},
                 {"brute_force_queries", brute_queries}};
  return result;
}

// Quantizing one real image (~500 descriptors) as the vocabulary grows, with
// each lookup: the samples' own vocabulary first, then grown with random
// descriptors (each farther than the radius from every word, so each becomes
// one; uniform, so cells stay balanced: real data is less kind), up to
// `largest` words.
struct Curve {
  std::vector<std::pair<double, double>> words_ms;  // (words, p50 ms)
  nlohmann::ordered_json json = nlohmann::ordered_json::array();
};

Curve QuantizeCurve(const std::vector<ImageFeatures>& samples, BowLookup lookup, size_t largest) {
  BowVocabularyOptions options;
  options.lookup = lookup;
  options.probe_cells = 4;
  BowVocabulary vocabulary(options);
  for (const ImageFeatures& f : samples) (void)vocabulary.QuantizeAndGrow(f.descriptors);
  const cv::Mat& query = samples[samples.size() / 2].descriptors;
  std::mt19937 rng(11);
  Curve curve;
  for (size_t target = 0; target <= largest; target = target == 0 ? 75'000 : target * 4) {
    while (vocabulary.size() < target) {
      cv::Mat batch(500, BowVocabulary::kDescriptorBytes, CV_8U);
      for (int r = 0; r < batch.rows; ++r) {
        for (int c = 0; c < batch.cols; ++c) batch.at<uint8_t>(r, c) = static_cast<uint8_t>(rng());
      }
      (void)vocabulary.QuantizeAndGrow(batch);
    }
    std::vector<double> ms;
    for (int i = 0; i < 20; ++i) {
      const Clock::time_point start = Clock::now();
      (void)vocabulary.Quantize(query);
      ms.push_back(MsSince(start));
    }
    const char* name = lookup == BowLookup::kExact ? "exact" : "cells";
    std::fprintf(stderr, "camera_detection_bench: quantize (%s) at %zu words: %.2f ms\n", name,
                 vocabulary.size(), Summarise(ms).p50);
    curve.json.push_back({{"lookup", name},
                          {"words", vocabulary.size()},
                          {"descriptors", query.rows},
                          {"quantize", Json(Summarise(ms))}});
    curve.words_ms.emplace_back(static_cast<double>(vocabulary.size()), Summarise(ms).p50);
  }
  return curve;
}

// The curves of the JSON above: per-keyframe latency against map size, and
// quantize cost against vocabulary size, both log-log.
std::string Chart(const std::vector<SizeResult>& sizes, const Curve& exact, const Curve& cells) {
  SvgPanel latency{"One camera keyframe, 5 candidates verified", "nodes in the map", "ms", {}};
  SvgSeries p50{"detect+verify p50", "#1f77b4", {}}, p99{"detect+verify p99", "#aec7e8", {}},
      retrieval{"retrieval p50", "#2ca02c", {}}, brute{"brute force p50", "#d62728", {}};
  for (const SizeResult& r : sizes) {
    p50.points.emplace_back(r.nodes, r.detect.p50);
    p99.points.emplace_back(r.nodes, r.detect.p99);
    retrieval.points.emplace_back(r.nodes, r.retrieval.p50);
    brute.points.emplace_back(r.nodes, r.brute.p50);
  }
  latency.series = {p50, p99, retrieval, brute};
  SvgPanel quantize{
      "Quantize one image (481 ORB)",
      "vocabulary words",
      "ms p50",
      {{"exact (MIH)", "#d62728", exact.words_ms}, {"cells (default)", "#1f77b4", cells.words_ms}}};
  return LogLogSvg({latency, quantize});
}

int Run(int queries, const std::string& svg_path) {
  const absl::StatusOr<std::string> root = RtabmapImageDir();
  if (!root.ok()) {
    std::fprintf(stderr, "camera_detection_bench: %s\n", root.status().ToString().c_str());
    return 1;
  }
  const std::vector<ImageFeatures> samples = SampleFeatures(*root);
  if (samples.empty()) {
    std::fprintf(stderr, "camera_detection_bench: no sample image decodes under %s/images\n",
                 root->c_str());
    return 1;
  }
  std::vector<SizeResult> sizes;
  nlohmann::ordered_json runs = nlohmann::ordered_json::array();
  for (const int nodes : {1000, 10'000, 100'000}) {
    sizes.push_back(RunAtSize(nodes, queries, samples));
    runs.push_back(sizes.back().json);
  }
  const Curve exact = QuantizeCurve(samples, BowLookup::kExact, 300'000);
  const Curve cells = QuantizeCurve(samples, BowLookup::kCells, 4'800'000);
  nlohmann::ordered_json quantize = exact.json;
  quantize.insert(quantize.end(), cells.json.begin(), cells.json.end());
  const nlohmann::ordered_json out = {{"bench", "camera_detection"},
                                      {"top_k", BowDetectorOptions().top_k},
                                      {"min_inliers", BowDetectorOptions().verifier.min_inliers},
                                      {"runs", runs},
                                      {"quantize_one_image", quantize}};
  std::printf("%s\n", DumpJson(out, 2).c_str());
  if (!svg_path.empty()) {
    std::ofstream(svg_path) << Chart(sizes, exact, cells);
    std::fprintf(stderr, "camera_detection_bench: chart in %s\n", svg_path.c_str());
  }
  return 0;
}

}  // namespace
}  // namespace loopmap

int main(int argc, char** argv) {
  int queries = 200;
  std::string svg = "camera_detection_bench.svg";
  CLI::App app(
      "One camera keyframe's detection + verification against brute-force retrieval with the "
      "same verification",
      "camera_detection_bench");
  app.add_option("--queries", queries, "query keyframes per index size")
      ->check(loopmap::AtLeast(1))
      ->capture_default_str();
  app.add_option("--svg", svg, "chart to write")->capture_default_str();
  if (std::optional<int> exit_code = loopmap::ParseBenchFlags(app, argc, argv)) return *exit_code;
  return loopmap::Run(queries, svg);
}
