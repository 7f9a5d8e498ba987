// Robust back end on M3500 (carlone) with seeded false loops: each
// configuration (RejectOutlierLoops with DCS or GNC-TLS, a kernel alone)
// against the plain least-squares solve of the SAME graph and of the clean
// graph in the same run. Prints one JSON object. Data from LOOPMAP_DATA.
//   robust_bench [--counts 10,100,1000] [--modes random,local,grouped]
//                [--configs incremental,gate+dcs,gate+gnc-tls] [--plain-ls 0|1]
//                [--repeat N]
// --plain-ls 0 skips the plain least-squares solve of each polluted graph
// (the slowest solves of a run; its plain_ls_* fields then read 0). --repeat
// N (default 1) runs the clean solve and each configuration N times and
// reports the fastest (the results are deterministic; the minimum is robust
// to a machine shared with other work). The *_cpu_ms fields are process CPU
// time (std::clock) of the same calls, which other processes inflate less.
// "incremental" is OutlierRejectionOptions::Method::kIncremental
// (incremental_loop_gate.h); "incremental+ceres-final" the same with stage 4
// solved on Ceres (reuse_factorisation = false; the same verdicts, poses
// within ~1e-10 m); the gate+ configs are kGateRobust with that kernel.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "base/json_number.h"
#include "client/graph_io/se2_graph_io.h"
#include "core/graph/optimizer/false_loop_injector.h"
#include "core/graph/optimizer/outlier_rejection.h"
#include "core/graph/optimizer/robust_se2_solver.h"
#include "tests/testing/real_data.h"
#include "tools/flags.h"

namespace loopmap {
namespace {

double CpuMs() { return 1e3 * static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }

bool Has(const std::vector<std::string>& list, const std::string& item) {
  for (const std::string& s : list) {
    if (s == item) return true;
  }
  return false;
}

int Run(const std::vector<int>& counts, const std::vector<std::string>& modes_wanted,
        const std::vector<std::string>& configs, bool plain_ls, int repeat) {
  const absl::StatusOr<std::filesystem::path> path =
      testing::RealDataPath("pose-graphs/carlone/input_M3500_g2o.g2o");
  if (!path.ok()) {
    std::fprintf(stderr, "robust_bench: %s\n", path.status().ToString().c_str());
    return 1;
  }
  absl::StatusOr<Se2GraphFile> graph = ReadSe2GraphFile(path->string());
  if (!graph.ok()) {
    std::fprintf(stderr, "%s\n", std::string(graph.status().message()).c_str());
    return 1;
  }
  if (!OptimizeSe2(graph->problem).ok()) return 1;  // Warm-up.
  absl::StatusOr<Se2OptimizerResult> clean = OptimizeSe2(graph->problem);
  if (!clean.ok()) return 1;
  double clean_ms = clean->summary.solve_seconds * 1e3, clean_cpu_ms = 1e300;
  for (int i = 0; i < repeat; ++i) {
    const double cpu_start = CpuMs();
    absl::StatusOr<Se2OptimizerResult> again = OptimizeSe2(graph->problem);
    if (!again.ok()) return 1;
    clean_cpu_ms = std::min(clean_cpu_ms, CpuMs() - cpu_start);
    clean_ms = std::min(clean_ms, again->summary.solve_seconds * 1e3);
  }
  nlohmann::ordered_json runs = nlohmann::ordered_json::array();
  for (int mode = 1; mode <= 3; ++mode) {
    const std::string mode_name(FalseLoopModeName(static_cast<FalseLoopOptions::Mode>(mode)));
    if (!Has(modes_wanted, mode_name)) continue;
    for (int count : counts) {
      FalseLoopOptions inject;
      inject.mode = static_cast<FalseLoopOptions::Mode>(mode);
      inject.count = count;
      absl::StatusOr<InjectedProblem> injected = InjectFalseLoops(graph->problem, inject);
      if (!injected.ok()) return 1;
      // The plain solve of the polluted graph is the run's slowest.
      Se2OptimizerResult plain;
      plain.poses = clean->poses;
      if (plain_ls) {
        absl::StatusOr<Se2OptimizerResult> solved = OptimizeSe2(injected->problem);
        if (!solved.ok()) return 1;
        plain = *std::move(solved);
      }
      for (const std::string& config : configs) {
        OutlierRejectionOptions options;
        if (config == "incremental" || config == "incremental+ceres-final") {
          options.method = OutlierRejectionOptions::Method::kIncremental;
          options.reuse_factorisation = config == "incremental";
        } else if (config == "gate+dcs" || config == "gate+gnc-tls") {
          options.method = OutlierRejectionOptions::Method::kGateRobust;
          options.robust.kernel = config == "gate+dcs" ? RobustKernel::kDcs : RobustKernel::kGncTls;
          if (options.robust.kernel == RobustKernel::kGncTls) options.robust.kernel_width = 16.27;
        } else {
          std::fprintf(stderr, "unknown config %s\n", config.c_str());
          return 1;
        }
        double cpu_start = CpuMs();
        absl::StatusOr<OutlierRejectionResult> r = RejectOutlierLoops(injected->problem, options);
        if (!r.ok()) return 1;
        double cpu_ms = CpuMs() - cpu_start;
        for (int i = 1; i < repeat; ++i) {
          cpu_start = CpuMs();
          absl::StatusOr<OutlierRejectionResult> again =
              RejectOutlierLoops(injected->problem, options);
          if (!again.ok()) return 1;
          cpu_ms = std::min(cpu_ms, CpuMs() - cpu_start);
          if (again->total_seconds < r->total_seconds) r = std::move(again);
        }
        int false_accepted = 0, true_loops = 0, true_kept = 0;
        for (int k : injected->injected) false_accepted += r->keep[k] ? 1 : 0;
        for (const LoopVerdict& v : r->verdicts) {
          if (!v.kept || v.edge < static_cast<int>(graph->problem.edges.size())) continue;
          const Se2Edge& e = injected->problem.edges[v.edge];
          std::fprintf(stderr, "false loop %d (%d -> %d) kept: %s; final chi2 %.4g, %.3f m\n",
                       v.edge, static_cast<int>(e.from.value()), static_cast<int>(e.to.value()),
                       v.reason.c_str(), v.chi2, v.error_m);
        }
        for (size_t k = 0; k < graph->problem.edges.size(); ++k) {
          if (IsOdometryEdge(graph->problem.edges[k])) continue;
          ++true_loops;
          true_kept += r->keep[k] ? 1 : 0;
        }
        // A graph without true loops, or a clean solve too fast for the
        // clock, makes a ratio null (JsonNumber).
        runs.push_back({{"mode", mode_name},
                        {"false_loops", count},
                        {"config", config},
                        {"rmse_to_clean_m", JsonNumber(PositionRmse(r->poses, clean->poses))},
                        {"false_accepted", false_accepted},
                        {"true_kept_pct", JsonNumber(100.0 * true_kept / true_loops)},
                        {"total_ms", JsonNumber(r->total_seconds * 1e3)},
                        {"x_clean_solve", JsonNumber(r->total_seconds * 1e3 / clean_ms)},
                        {"first_stage_ms", JsonNumber((r->gate_seconds + r->robust_seconds) * 1e3)},
                        {"final_ms", JsonNumber(r->final_seconds * 1e3)},
                        {"plain_ls_rmse_m", JsonNumber(PositionRmse(plain.poses, clean->poses))},
                        {"plain_ls_ms", JsonNumber(plain.summary.solve_seconds * 1e3)},
                        {"resolves", r->incremental_resolves},
                        {"freed_nodes", r->incremental_freed_nodes},
                        {"searches", r->incremental_searches},
                        {"nearby_path_rejected", r->incremental_nearby_path_rejected},
                        {"quarantined", r->quarantined},
                        {"variance_factor", JsonNumber(r->variance_factor)},
                        {"pre_solve_readmitted", r->pre_solve_readmitted},
                        {"final_solves", r->final_solves},
                        {"final_iterations", r->final_iterations},
                        {"final_pattern_reuses", r->final_pattern_reuses},
                        {"total_cpu_ms", JsonNumber(cpu_ms)},
                        {"x_clean_cpu", JsonNumber(cpu_ms / clean_cpu_ms)}});
      }
    }
  }
  const nlohmann::ordered_json out = {{"dataset", "M3500"},
                                      {"clean_solve_ms", JsonNumber(clean_ms)},
                                      {"clean_cpu_ms", JsonNumber(clean_cpu_ms)},
                                      {"runs", runs}};
  std::printf("%s\n", DumpJson(out, 2).c_str());
  return 0;
}

}  // namespace
}  // namespace loopmap

int main(int argc, char** argv) {
  std::vector<int> counts = {10, 100, 1000};
  std::vector<std::string> modes = {"random", "local", "grouped"};
  std::vector<std::string> configs = {"incremental", "gate+dcs", "gate+gnc-tls"};
  bool plain_ls = true;
  int repeat = 1;
  CLI::App app(
      "Robust back end on M3500 with seeded false loops: each configuration against plain least "
      "squares of the same graph",
      "robust_bench");
  app.add_option("--counts", counts, "false loops injected, comma-separated")
      ->delimiter(',')
      ->check(loopmap::AtLeast(0))
      ->capture_default_str();
  app.add_option("--modes", modes, "false-loop placements, comma-separated")
      ->delimiter(',')
      ->check(CLI::IsMember({"random", "local", "grouped"}))
      ->capture_default_str();
  app.add_option("--configs", configs, "outlier-rejection configurations, comma-separated")
      ->delimiter(',')
      ->check(CLI::IsMember({"incremental", "incremental+ceres-final", "gate+dcs", "gate+gnc-tls"}))
      ->capture_default_str();
  loopmap::AddChoice(app, "--plain-ls", plain_ls, {{"0", false}, {"1", true}},
                     "also solve each polluted graph by plain least squares (4-16 s each)");
  app.add_option("--repeat", repeat, "runs per solve; the fastest is reported")
      ->check(loopmap::AtLeast(1))
      ->capture_default_str();
  if (std::optional<int> exit_code = loopmap::ParseBenchFlags(app, argc, argv)) {
    return *exit_code;
  }
  return loopmap::Run(counts, modes, configs, plain_ls, repeat);
}
