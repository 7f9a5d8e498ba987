// Scan Context retrieval (ring-key kd-tree + re-ranking vs brute force) at 1k,
// 10k and 100k nodes, PLICP per pair, and detection + verification per
// keyframe (query + ICP on the best 3 candidates). Nodes are descriptors of
// real intel scans (LOOPMAP_DATA/laser/carmen/intel-corrected.log.gz) with
// every range perturbed by N(0, 5 cm) and 5 % of the beams dropped, a fresh
// perturbation per node (seed 42), so the 100k nodes are distinct but
// scan-like. Output: Google Benchmark JSON (--benchmark_format=json).
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "client/datasets/carmen_reader.h"
#include "core/appearance/laser/scan_context.h"
#include "core/appearance/laser/scan_context_index.h"
#include "core/detection/laser_detector.h"
#include "core/verification/laser/icp2d.h"
#include "tests/testing/real_data.h"

namespace loopmap {
namespace {

const CarmenLog& Intel() {
  static const CarmenLog* log = [] {
    const absl::StatusOr<std::filesystem::path> path =
        testing::RealDataPath("laser/carmen/intel-corrected.log.gz");
    absl::StatusOr<CarmenLog> l = path.ok() ? ReadCarmenLog(*path) : path.status();
    if (!l.ok()) {
      std::fprintf(stderr, "scan_context_bench: %s\n", l.status().ToString().c_str());
      std::exit(1);
    }
    return new CarmenLog(*std::move(l));
  }();
  return *log;
}

ScanContext Perturbed(const CarmenScan& s, std::mt19937& rng) {
  std::normal_distribution<float> noise(0.f, 0.05f);
  std::uniform_real_distribution<float> u(0.f, 1.f);
  std::vector<float> ranges = s.scan.ranges;
  for (float& r : ranges) {
    if (r <= 0.f) continue;
    r = u(rng) < 0.05f ? 0.f : std::max(0.01f, r + noise(rng));
  }
  return *MakeScanContext(s.scan.angle_min, s.scan.angle_increment, ranges, {});
}

struct Fixture {
  ScanContextIndex index;
  std::vector<ScanContext> queries;
  std::vector<LaserPoints> points;  // Per intel scan.
};

const Fixture& FixtureOf(int n) {
  static std::map<int, std::unique_ptr<Fixture>> cache;
  auto& f = cache[n];
  if (f) return *f;
  f = std::make_unique<Fixture>();
  const CarmenLog& log = Intel();
  std::mt19937 rng(42);
  for (int i = 0; i < n; ++i)
    f->index.Add(NodeId(i), Perturbed(log.scans[i % log.scans.size()], rng));
  for (int q = 0; q < 64; ++q)
    f->queries.push_back(Perturbed(log.scans[(q * 37) % log.scans.size()], rng));
  for (const CarmenScan& s : log.scans) {
    f->points.push_back(ScanToPoints(s.scan.angle_min, s.scan.angle_increment, s.scan.ranges));
  }
  return *f;
}

void BM_IndexedQuery(benchmark::State& state) {
  const Fixture& f = FixtureOf(static_cast<int>(state.range(0)));
  size_t q = 0;
  for (auto _ : state) {
    auto r = f.index.Query(f.queries[q++ % f.queries.size()], 5, [](NodeId) { return true; });
    benchmark::DoNotOptimize(r);
  }
  state.counters["nodes"] = static_cast<double>(f.index.size());
  state.counters["bytes_per_node"] = static_cast<double>(f.index.MemoryBytes()) / f.index.size();
}

void BM_BruteForceQuery(benchmark::State& state) {
  const Fixture& f = FixtureOf(static_cast<int>(state.range(0)));
  size_t q = 0;
  for (auto _ : state) {
    auto r =
        f.index.BruteForceQuery(f.queries[q++ % f.queries.size()], 5, [](NodeId) { return true; });
    benchmark::DoNotOptimize(r);
  }
  state.counters["nodes"] = static_cast<double>(f.index.size());
}

void BM_RingKeyOnly(benchmark::State& state) {
  const Fixture& f = FixtureOf(static_cast<int>(state.range(0)));
  size_t q = 0;
  for (auto _ : state) {
    auto r = f.index.RingKeyNeighbours(f.queries[q++ % f.queries.size()], 25,
                                       [](NodeId) { return true; });
    benchmark::DoNotOptimize(r);
  }
}

// One PLICP registration between intel scans i and i + 1, odometry-seeded.
void BM_IcpPair(benchmark::State& state) {
  const Fixture& f = FixtureOf(1000);
  const CarmenLog& log = Intel();
  size_t i = 1;
  for (auto _ : state) {
    const size_t a = i - 1, b = i;
    auto r = RegisterScans(f.points[a], f.points[b],
                           Between(log.scans[a].T_odom_robot, log.scans[b].T_odom_robot));
    benchmark::DoNotOptimize(r);
    i = i % (log.scans.size() - 1) + 1;
  }
}

// Detection + verification of one keyframe: descriptor of the query scan,
// indexed query, ICP on the best 3 candidates (points of the intel scan each
// node was made from, seeded with the descriptor yaw).
void BM_DetectAndVerify(benchmark::State& state) {
  const Fixture& f = FixtureOf(static_cast<int>(state.range(0)));
  const CarmenLog& log = Intel();
  size_t q = 0;
  for (auto _ : state) {
    const CarmenScan& s = log.scans[(q++ * 37) % log.scans.size()];
    const ScanContext d =
        *MakeScanContext(s.scan.angle_min, s.scan.angle_increment, s.scan.ranges, {});
    const LaserPoints p = ScanToPoints(s.scan.angle_min, s.scan.angle_increment, s.scan.ranges);
    auto matches = f.index.Query(d, 3, [](NodeId) { return true; });
    for (const auto& m : matches) {
      auto r = RegisterScans(f.points[m.id.value() % log.scans.size()], p,
                             {0, 0, m.yaw_candidate_query_rad});
      benchmark::DoNotOptimize(r);
    }
  }
}

// The server's detector (DetectLaser with the default LaserDetectorOptions)
// on one keyframe: retrieval, the nearest-node search over the whole graph,
// and ICP from several seeds until the registration budget is spent. Node i
// sits at the corrected pose of intel scan i % 910 with variance 3 m, so the
// gate lets many candidates through (a worst case for the budget); the query
// is a real intel scan at its corrected pose.
void BM_DetectLaser(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Fixture& f = FixtureOf(n);
  const CarmenLog& log = Intel();
  PoseGraph graph;
  for (int i = 0; i < n; ++i) {
    graph.nodes.push_back({NodeId(i), log.scans[i % log.scans.size()].T_world_robot, 3.0});
  }
  const LaserDetectorOptions options;
  size_t q = 0;
  int accepted = 0, runs = 0;
  for (auto _ : state) {
    const CarmenScan& s = log.scans[(q++ * 37) % log.scans.size()];
    const ScanContext d =
        *MakeScanContext(s.scan.angle_min, s.scan.angle_increment, s.scan.ranges, {});
    const LaserPoints p = ScanToPoints(s.scan.angle_min, s.scan.angle_increment, s.scan.ranges);
    auto points = [&](NodeId id) { return &f.points[id.value() % log.scans.size()]; };
    auto eligible = [](NodeId) { return true; };
    Detection det = DetectLaser({NodeId(n), s.T_world_robot, 3.0, &d, &p},
                                {f.index, graph, points, eligible}, options);
    accepted += det.accepted.has_value();
    ++runs;
    benchmark::DoNotOptimize(det);
  }
  state.counters["accepted_fraction"] = runs > 0 ? static_cast<double>(accepted) / runs : 0.0;
}

BENCHMARK(BM_IndexedQuery)->Arg(1000)->Arg(10000)->Arg(100000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RingKeyOnly)->Arg(1000)->Arg(10000)->Arg(100000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BruteForceQuery)->Arg(1000)->Arg(10000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_BruteForceQuery)->Arg(100000)->Iterations(3)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_IcpPair)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DetectAndVerify)->Arg(1000)->Arg(10000)->Arg(100000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DetectLaser)->Arg(1000)->Arg(10000)->Arg(100000)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace loopmap

BENCHMARK_MAIN();
