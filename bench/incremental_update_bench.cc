// The server's update after an accepted closure, measured on the standard
// graphs streamed node by node, for two methods in the same run:
//   incremental_smoother  iSAM2-style incremental smoothing without Ceres
//                         (core/graph/optimizer/incremental_smoother.h), updated
//                         at every node; timed per node and at the nodes that
//                         bring a loop edge; after the stream, Converge's full
//                         Gauss-Newton passes finish the solve.
//   warm_ceres_baseline   what loopmapd does today (CorrectGraph: a fresh Ceres
//                         problem over the whole graph so far, warm-started
//                         from the current estimate, EngineOptions' optimizer
//                         settings) at every --baseline-every'th node that
//                         brings a loop edge (1: all; 0: skip the baseline).
//                         Subsampled, each solve absorbs several closures, so
//                         its times lean high.
// Prints p50 / p99 / max per method and graph, the final chi2s against a batch
// solve of the whole file in the same run (the reference), and how many
// updates stayed under issue 4's targets (M3500 5 ms, city10000 20 ms).
// Progress on stderr. Data from LOOPMAP_DATA.
//   incremental_update_bench [--graph M3500|city10000] [--max-updates N]
//                            [--baseline-every K] [--relinearize-top-budget N]
//   --max-updates caps the baseline's solves (the smoother always streams the
//   whole graph). Default: both graphs, baseline at every closure (city10000's
//   baseline is by far the longest part; --baseline-every 20 makes it a quick
//   run).
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <ctime>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "base/json_number.h"
#include "bench/percentile.h"
#include "client/graph_io/se2_graph_io.h"
#include "core/engine/engine_options.h"
#include "core/graph/optimizer/incremental_smoother.h"
#include "core/graph/optimizer/se2_optimizer.h"
#include "tests/testing/real_data.h"
#include "tools/flags.h"

namespace loopmap {
namespace {

struct Graph {
  const char* name;
  const char* path;  // Under LOOPMAP_DATA.
  double target_ms;  // Issue 4's p99 target.
};

// CPU time of the calling thread, so the other processes on a shared machine
// can be told apart from the smoother's own cost.
double ThreadCpuMs() {
  timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e3 + static_cast<double>(t.tv_nsec) * 1e-6;
}

int UnderTarget(const std::vector<double>& v, double target) {
  return static_cast<int>(
      std::count_if(v.begin(), v.end(), [&](double ms) { return ms <= target; }));
}

// Edges by arrival: an edge arrives with its newer node.
std::vector<std::vector<int>> Arrivals(const Se2Problem& file) {
  std::vector<std::vector<int>> arriving(file.poses.size());
  for (size_t e = 0; e < file.edges.size(); ++e) {
    const Se2Edge& edge = file.edges[e];
    arriving[static_cast<size_t>(std::max(edge.from.value(), edge.to.value()))].push_back(
        static_cast<int>(e));
  }
  return arriving;
}

// The new node where odometry from its predecessor's estimate puts it (or the
// file's guess if it has no odometry edge); whether it brings a loop edge.
std::pair<Pose2, bool> Arrive(const Se2Problem& file, const std::vector<int>& arriving, size_t n,
                              const Pose2& T_world_previous) {
  Pose2 guess = file.poses[n];
  bool loop = false;
  for (int e : arriving) {
    const Se2Edge& edge = file.edges[static_cast<size_t>(e)];
    if (edge.to.value() == static_cast<int64_t>(n) &&
        edge.from.value() == static_cast<int64_t>(n) - 1) {
      guess = Compose(T_world_previous, edge.T_from_to);
    } else {
      loop = true;
    }
  }
  return {guess, loop};
}

// The incremental smoother over the whole stream, then Converge; the JSON
// object of its run (null if the smoother fails). `batch_chi2` is the
// reference optimum. `checkpoint_chi2` receives the chi2 of the graph so far
// after every `every`-th loop update (where the baseline solves), untimed.
nlohmann::ordered_json RunSmoother(const Graph& g, const Se2Problem& file, double batch_chi2,
                                   const IncrementalSmootherOptions& options, int every,
                                   std::vector<double>* checkpoint_chi2) {
  const std::vector<std::vector<int>> arriving = Arrivals(file);
  absl::StatusOr<IncrementalSmoother> smoother =
      IncrementalSmoother::Create(file.poses[0], options);
  if (!smoother.ok()) return nullptr;
  std::vector<double> node_ms, loop_ms, loop_cpu_ms, loop_top;
  int loops = 0;
  for (size_t n = 1; n < file.poses.size(); ++n) {
    const auto [guess, loop] =
        Arrive(file, arriving[n], n, smoother->Estimate(NodeId(static_cast<int64_t>(n) - 1)));
    std::vector<Se2Edge> edges;
    for (int e : arriving[n]) edges.push_back(file.edges[static_cast<size_t>(e)]);
    const double cpu_start = ThreadCpuMs();
    const auto start = std::chrono::steady_clock::now();
    absl::StatusOr<IncrementalUpdateSummary> summary = smoother->Update({guess}, edges);
    const double ms = MsSince(start);
    const double cpu_ms = ThreadCpuMs() - cpu_start;
    if (!summary.ok()) {
      std::fprintf(stderr, "%s: node %zu: %s\n", g.name, n,
                   std::string(summary.status().message()).c_str());
      return nullptr;
    }
    node_ms.push_back(ms);
    if (loop) {
      loop_ms.push_back(ms);
      loop_cpu_ms.push_back(cpu_ms);
      loop_top.push_back(summary->top_variables);
      if (every > 0 && loops++ % every == 0) checkpoint_chi2->push_back(smoother->Chi2());
    }
    if (n % 2000 == 0) {
      std::fprintf(stderr,
                   "incremental_update_bench: %s smoother: node %zu of %zu, loop updates so far "
                   "p50 %.2f ms p99 %.2f ms\n",
                   g.name, n, file.poses.size(), Percentile(loop_ms, 0.5),
                   Percentile(loop_ms, 0.99));
    }
  }
  const double streamed_chi2 = Se2Chi2(file, smoother->Estimate());
  const auto start = std::chrono::steady_clock::now();
  absl::StatusOr<IncrementalConvergeSummary> converged = smoother->Converge();
  const double converge_ms = MsSince(start);
  if (!converged.ok()) return nullptr;
  const double final_chi2 = Se2Chi2(file, smoother->Estimate());
  // Counts of cliques, so integers.
  const auto top = [&](double q) { return static_cast<int64_t>(Percentile(loop_top, q)); };
  const int64_t top_max =
      loop_top.empty() ? 0
                       : static_cast<int64_t>(*std::max_element(loop_top.begin(), loop_top.end()));
  return {{"loop_updates", loop_ms.size()},
          {"loop_update_ms", PercentilesJson(loop_ms)},
          {"loop_updates_under_target", UnderTarget(loop_ms, g.target_ms)},
          {"loop_update_thread_cpu_ms", PercentilesJson(loop_cpu_ms)},
          {"loop_updates_under_target_cpu", UnderTarget(loop_cpu_ms, g.target_ms)},
          {"node_updates", node_ms.size()},
          {"node_update_ms", PercentilesJson(node_ms)},
          {"node_updates_under_target", UnderTarget(node_ms, g.target_ms)},
          {"loop_update_top_variables", {{"p50", top(0.5)}, {"p99", top(0.99)}, {"max", top_max}}},
          {"streamed_chi2", JsonNumber(streamed_chi2)},
          {"streamed_relative_gap", JsonNumber((streamed_chi2 - batch_chi2) / batch_chi2)},
          {"converge_passes", converged->passes},
          {"converge_ms", JsonNumber(converge_ms)},
          {"converged_chi2", JsonNumber(final_chi2)},
          {"converged_relative_gap", JsonNumber((final_chi2 - batch_chi2) / batch_chi2)}};
}

// The warm full Ceres re-solve at every `every`-th node that brings a loop
// edge, at most `max_updates` solves (0: no cap); the JSON object of its run
// (null when `every` is 0).
// `solved_chi2` receives each solve's final chi2 (the optimum of the graph so
// far, unless Ceres stalls).
nlohmann::ordered_json RunBaseline(const Graph& g, const Se2Problem& file, int every,
                                   int max_updates, std::vector<double>* solved_chi2) {
  if (every <= 0) return nullptr;
  const Se2OptimizerOptions options = EngineOptions().optimizer;
  const std::vector<std::vector<int>> arriving = Arrivals(file);
  Se2Problem growing;
  growing.poses.push_back(file.poses[0]);
  std::vector<double> update_ms;
  int loops = 0;
  for (size_t n = 1; n < file.poses.size(); ++n) {
    const auto [guess, loop] = Arrive(file, arriving[n], n, growing.poses[n - 1]);
    for (int e : arriving[n]) growing.edges.push_back(file.edges[static_cast<size_t>(e)]);
    growing.poses.push_back(guess);
    if (!loop || loops++ % every != 0 ||
        (max_updates > 0 && static_cast<int>(update_ms.size()) >= max_updates)) {
      continue;
    }
    const auto start = std::chrono::steady_clock::now();
    absl::StatusOr<Se2OptimizerResult> solved = OptimizeSe2(growing, options);
    const double ms = MsSince(start);
    if (!solved.ok()) {
      std::fprintf(stderr, "%s: node %zu: %s\n", g.name, n,
                   std::string(solved.status().message()).c_str());
      solved_chi2->push_back(-1.0);  // Keeps the checkpoints aligned; no gap.
      continue;
    }
    growing.poses = solved->poses;
    update_ms.push_back(ms);
    solved_chi2->push_back(solved->summary.final_chi2);
    if (update_ms.size() % 200 == 0) {
      std::fprintf(stderr,
                   "incremental_update_bench: %s baseline: %zu updates, node %zu of %zu, so far "
                   "p50 %.1f ms p99 %.1f ms\n",
                   g.name, update_ms.size(), n, file.poses.size(), Percentile(update_ms, 0.5),
                   Percentile(update_ms, 0.99));
    }
  }
  return {{"every", every},
          {"updates", update_ms.size()},
          {"update_ms", PercentilesJson(update_ms)},
          {"updates_under_target", UnderTarget(update_ms, g.target_ms)},
          {"streamed_final_chi2", JsonNumber(Se2Chi2(file, growing.poses))}};
}

// Both methods on `file`; returns the JSON object of its run.
nlohmann::ordered_json Run(const Graph& g, const Se2Problem& file, int max_updates,
                           int baseline_every, const IncrementalSmootherOptions& smoother_options) {
  Se2OptimizerOptions batch_options;  // The batch reference: spanning tree, LM.
  const auto start = std::chrono::steady_clock::now();
  absl::StatusOr<Se2OptimizerResult> batch = OptimizeSe2(file, batch_options);
  const double batch_ms = MsSince(start);
  const double batch_chi2 = batch.ok() ? batch->summary.final_chi2 : -1.0;
  std::vector<double> smoother_chi2, baseline_chi2;
  nlohmann::ordered_json smoother =
      RunSmoother(g, file, batch_chi2, smoother_options, baseline_every, &smoother_chi2);
  std::fprintf(stderr, "incremental_update_bench: %s smoother done\n", g.name);
  nlohmann::ordered_json baseline =
      RunBaseline(g, file, baseline_every, max_updates, &baseline_chi2);
  // How far the smoother's estimate trails the optimum of the graph so far
  // (the baseline's converged solve) at the same updates.
  std::vector<double> gaps;
  for (size_t k = 0; k < smoother_chi2.size() && k < baseline_chi2.size(); ++k) {
    if (baseline_chi2[k] > 0)
      gaps.push_back((smoother_chi2[k] - baseline_chi2[k]) / baseline_chi2[k]);
  }
  nlohmann::ordered_json gap = nullptr;
  if (!gaps.empty()) {
    gap = {{"checkpoints", gaps.size()},
           {"p50", JsonNumber(Percentile(gaps, 0.5))},
           {"p99", JsonNumber(Percentile(gaps, 0.99))},
           {"max", JsonNumber(*std::max_element(gaps.begin(), gaps.end()))}};
  }
  return {{"graph", g.name},
          {"nodes", file.num_nodes()},
          {"edges", file.edges.size()},
          {"target_p99_ms", g.target_ms},
          {"relinearize_top_budget", smoother_options.relinearize_top_budget},
          {"batch_chi2", JsonNumber(batch_chi2)},
          {"batch_solve_ms", JsonNumber(batch_ms)},
          {"incremental_smoother", std::move(smoother)},
          {"warm_ceres_baseline", std::move(baseline)},
          {"smoother_chi2_relative_gap_to_baseline_at_its_solves", std::move(gap)}};
}

}  // namespace
}  // namespace loopmap

int main(int argc, char** argv) {
  int max_updates = 0;
  int baseline_every = 1;
  loopmap::IncrementalSmootherOptions smoother_options;
  std::string only;
  CLI::App app(
      "The server's update after each closure on M3500 and city10000 streamed node by node: the "
      "incremental smoother against a warm full Ceres re-solve",
      "incremental_update_bench");
  app.add_option("--graph", only, "only this graph: M3500 or city10000 (default both)")
      ->check(CLI::IsMember({"M3500", "city10000"}));
  app.add_option("--max-updates", max_updates, "stop after this many updates (0 = all)")
      ->check(loopmap::AtLeast(0))
      ->capture_default_str();
  app.add_option("--baseline-every", baseline_every,
                 "run the warm Ceres baseline on every N-th update")
      ->check(loopmap::AtLeast(1))
      ->capture_default_str();
  app.add_option("--relinearize-top-budget", smoother_options.relinearize_top_budget,
                 "IncrementalSmootherOptions::relinearize_top_budget")
      ->capture_default_str();
  if (std::optional<int> exit_code = loopmap::ParseBenchFlags(app, argc, argv)) return *exit_code;
  const loopmap::Graph graphs[] = {
      {"M3500", "pose-graphs/carlone/input_M3500_g2o.g2o", 5.0},
      {"city10000", "pose-graphs/se-sync/city10000.g2o", 20.0},
  };
  // Every graph's file before any output, so that a missing one fails alone.
  for (const loopmap::Graph& g : graphs) {
    if (!only.empty() && only != g.name) continue;
    if (const auto path = loopmap::testing::RealDataPath(g.path); !path.ok()) {
      std::fprintf(stderr, "incremental_update_bench: %s\n", path.status().ToString().c_str());
      return 1;
    }
  }
  nlohmann::ordered_json runs = nlohmann::ordered_json::array();
  for (const loopmap::Graph& g : graphs) {
    if (!only.empty() && only != g.name) continue;
    absl::StatusOr<loopmap::Se2GraphFile> file =
        loopmap::ReadSe2GraphFile(loopmap::testing::RealDataPath(g.path)->string());
    if (!file.ok()) {
      std::fprintf(stderr, "%s\n", std::string(file.status().message()).c_str());
      return 1;
    }
    runs.push_back(loopmap::Run(g, file->problem, max_updates, baseline_every, smoother_options));
  }
  const nlohmann::ordered_json out = {
      {"benchmark", "incremental_update"},
      {"methods",
       {{"incremental_smoother",
         "iSAM2-style Bayes tree, no Ceres, default IncrementalSmootherOptions"},
        {"warm_ceres_baseline", "warm full Ceres re-solve (loopmapd today)"}}},
      {"runs", runs}};
  std::printf("%s\n", loopmap::DumpJson(out, 2).c_str());
  return 0;
}
