// The server's update after an accepted closure, measured on the standard
// graphs streamed node by node: what loopmapd does today (CorrectGraph: a
// fresh Ceres problem over the whole graph so far, warm-started from the
// current estimate, EngineOptions' optimizer settings) at every node that
// brings a loop edge. Prints p50 / p99 / max per graph, the final chi2
// against a batch solve of the whole file in the same run (the reference),
// and how many updates stayed under issue 4's targets (M3500 5 ms, city10000
// 20 ms). Progress on stderr. Data from LOOPMAP_DATA.
//   incremental_update_bench [--graph M3500|city10000] [--max-updates N]
//   (default: both graphs, every update; city10000 takes ~25 min)
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "client/graph_io/se2_graph_io.h"
#include "core/engine/engine_options.h"
#include "core/graph/optimizer/se2_optimizer.h"

namespace loopmap {
namespace {

struct Graph {
  const char* name;
  const char* path;  // Under LOOPMAP_DATA.
  double target_ms;  // Issue 4's p99 target.
};

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * static_cast<double>(v.size())))];
}

// Streams `file` node by node; returns the JSON object of its run.
std::string Run(const Graph& g, const Se2Problem& file, int max_updates) {
  const Se2OptimizerOptions options = EngineOptions().optimizer;
  // Edges by arrival: an edge arrives with its newer node.
  std::vector<std::vector<int>> arriving(file.poses.size());
  for (size_t e = 0; e < file.edges.size(); ++e) {
    const Se2Edge& edge = file.edges[e];
    arriving[static_cast<size_t>(std::max(edge.from.value(), edge.to.value()))].push_back(
        static_cast<int>(e));
  }
  Se2Problem growing;
  growing.poses.push_back(file.poses[0]);
  std::vector<double> update_ms;
  int under_target = 0;
  for (size_t n = 1; n < file.poses.size(); ++n) {
    // The new node where odometry from its predecessor puts it (or the
    // file's guess if it has no odometry edge).
    Pose2 guess = file.poses[n];
    bool loop = false;
    for (int e : arriving[n]) {
      const Se2Edge& edge = file.edges[static_cast<size_t>(e)];
      if (edge.to.value() == static_cast<int64_t>(n) &&
          edge.from.value() == static_cast<int64_t>(n) - 1) {
        guess = Compose(growing.poses[n - 1], edge.T_from_to);
      } else {
        loop = true;
      }
      growing.edges.push_back(edge);
    }
    growing.poses.push_back(guess);
    if (!loop || (max_updates > 0 && static_cast<int>(update_ms.size()) >= max_updates)) continue;
    const auto start = std::chrono::steady_clock::now();
    absl::StatusOr<Se2OptimizerResult> solved = OptimizeSe2(growing, options);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    if (!solved.ok()) {
      std::fprintf(stderr, "%s: node %zu: %s\n", g.name, n,
                   std::string(solved.status().message()).c_str());
      continue;
    }
    growing.poses = solved->poses;
    update_ms.push_back(ms);
    under_target += ms <= g.target_ms;
    if (update_ms.size() % 200 == 0) {
      std::fprintf(stderr,
                   "incremental_update_bench: %s: %zu updates, node %zu of %zu, so far p50 %.1f "
                   "ms p99 %.1f ms\n",
                   g.name, update_ms.size(), n, file.poses.size(), Percentile(update_ms, 0.5),
                   Percentile(update_ms, 0.99));
    }
  }
  Se2OptimizerOptions batch_options;  // The batch reference: spanning tree, LM.
  const auto start = std::chrono::steady_clock::now();
  absl::StatusOr<Se2OptimizerResult> batch = OptimizeSe2(file, batch_options);
  const double batch_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  const double streamed_chi2 = Se2Chi2(file, growing.poses);
  char out[768];
  std::snprintf(
      out, sizeof(out),
      R"(  {"graph": "%s", "nodes": %d, "updates": %zu, "update_ms": {"p50": %.2f, "p99": %.2f, )"
      R"("max": %.2f}, "target_p99_ms": %.0f, "updates_under_target": %d, )"
      R"("streamed_final_chi2": %.6f, "batch_chi2": %.6f, "batch_solve_ms": %.1f})",
      g.name, file.num_nodes(), update_ms.size(), Percentile(update_ms, 0.5),
      Percentile(update_ms, 0.99),
      update_ms.empty() ? 0.0 : *std::max_element(update_ms.begin(), update_ms.end()), g.target_ms,
      under_target, streamed_chi2, batch.ok() ? batch->summary.final_chi2 : -1.0, batch_ms);
  return out;
}

}  // namespace
}  // namespace loopmap

int main(int argc, char** argv) {
  int max_updates = 0;
  std::string only;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (std::string(argv[i]) == "--max-updates") max_updates = std::atoi(argv[i + 1]);
    if (std::string(argv[i]) == "--graph") only = argv[i + 1];
  }
  const char* data = std::getenv("LOOPMAP_DATA");
  const std::string root = data ? data : "../shared/data";
  const loopmap::Graph graphs[] = {
      {"M3500", "/pose-graphs/carlone/input_M3500_g2o.g2o", 5.0},
      {"city10000", "/pose-graphs/se-sync/city10000.g2o", 20.0},
  };
  std::printf(
      "{\"benchmark\": \"incremental_update\", \"method\": \"warm full Ceres re-solve "
      "(loopmapd today)\", \"runs\": [\n");
  bool first = true;
  for (const loopmap::Graph& g : graphs) {
    if (!only.empty() && only != g.name) continue;
    absl::StatusOr<loopmap::Se2GraphFile> file = loopmap::ReadSe2GraphFile(root + g.path);
    if (!file.ok()) {
      std::fprintf(stderr, "%s\n", std::string(file.status().message()).c_str());
      return 1;
    }
    std::printf("%s%s", first ? "" : ",\n", loopmap::Run(g, file->problem, max_updates).c_str());
    std::fflush(stdout);
    first = false;
  }
  std::printf("\n]}\n");
  return 0;
}
