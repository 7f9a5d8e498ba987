// robust_graphs_bench: `loopmap optimize --robust` (RejectOutlierLoops with
// its defaults) on every 2-D pose graph of the dev set, as given (none has a
// false loop) and with seeded false loops injected (Vertigo's protocol,
// false_loop_injector.h), each against the plain least-squares solve of the
// clean graph in the same run. Prints one JSON object; progress on stderr.
// Data from LOOPMAP_DATA.
//   robust_graphs_bench [--graphs NAME,...] [--counts 0,1000]
//                       [--modes random,local,grouped] [--repeat N]
// Per graph and injection: loops and the true ones kept (kept_pct), false
// loops kept, the rejected true loops by the stage that rejected them,
// RMSE of the robust solution to the clean optimum, and the robust time
// against the clean solve's (x_clean_solve). --repeat N reports the fastest
// of N runs of each (the results are deterministic). Count 0 is the graph
// as given and ignores --modes.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "base/json_number.h"
#include "client/graph_io/se2_graph_io.h"
#include "core/graph/optimizer/false_loop_injector.h"
#include "core/graph/optimizer/outlier_rejection.h"
#include "core/graph/optimizer/se2_optimizer.h"
#include "tests/testing/real_data.h"
#include "tools/flags.h"

namespace loopmap {
namespace {

struct DevGraph {
  const char* name;
  const char* path;  // Relative to LOOPMAP_DATA.
};

// Every 2-D graph of ../shared/data/pose-graphs (sphere2500 and torus3D are
// 3-D; the Vertigo ring has only 26 loops but is a graph users have).
constexpr DevGraph kGraphs[] = {
    {"M3500", "pose-graphs/carlone/input_M3500_g2o.g2o"},
    {"intel", "pose-graphs/se-sync/intel.g2o"},
    {"city10000", "pose-graphs/se-sync/city10000.g2o"},
    {"manhattan", "pose-graphs/se-sync/manhattan.g2o"},
    {"M3500-olson", "pose-graphs/vertigo/manhattan/manhattanOlson3500_Olson.g2o"},
    {"M3500-vertigo", "pose-graphs/vertigo/manhattan/manhattanOlson3500_g2o.g2o"},
    {"ring", "pose-graphs/vertigo/ring/ring.g2o"},
    {"ringCity", "pose-graphs/vertigo/ringCity/ringCity.g2o"},
};

nlohmann::ordered_json RunOne(const Se2Problem& clean_problem, const Se2OptimizerResult& clean,
                              double clean_ms, const InjectedProblem& injected, int repeat) {
  std::optional<OutlierRejectionResult> best;
  for (int i = 0; i < repeat; ++i) {
    absl::StatusOr<OutlierRejectionResult> r = RejectOutlierLoops(injected.problem);
    if (!r.ok()) {
      std::fprintf(stderr, "robust_graphs_bench: %s\n", r.status().ToString().c_str());
      std::exit(1);
    }
    if (!best || r->total_seconds < best->total_seconds) best = *std::move(r);
  }
  const OutlierRejectionResult& r = *best;
  int false_kept = 0, true_loops = 0, true_kept = 0;
  for (int k : injected.injected) false_kept += r.keep[k] ? 1 : 0;
  std::map<std::string, int> rejected_by_stage;
  for (const LoopVerdict& v : r.verdicts) {
    if (v.edge >= static_cast<int>(clean_problem.edges.size())) continue;  // Injected.
    ++true_loops;
    if (v.kept) {
      ++true_kept;
    } else {
      ++rejected_by_stage[std::string(LoopStageName(v.stage))];
    }
  }
  nlohmann::ordered_json stages = nlohmann::ordered_json::object();
  for (const auto& [stage, n] : rejected_by_stage) stages[stage] = n;
  return {{"loops", true_loops},
          {"kept", true_kept},
          {"rejected", true_loops - true_kept},
          {"kept_pct", JsonNumber(true_loops > 0 ? 100.0 * true_kept / true_loops : 100.0)},
          {"rejected_by_stage", std::move(stages)},
          {"false_kept", false_kept},
          {"rmse_to_clean_m", JsonNumber(PositionRmse(r.poses, clean.poses))},
          {"robust_ms", JsonNumber(r.total_seconds * 1e3)},
          {"x_clean_solve", JsonNumber(r.total_seconds * 1e3 / clean_ms)},
          {"variance_factor", JsonNumber(r.variance_factor)}};
}

int Run(const std::vector<std::string>& graphs, const std::vector<int>& counts,
        const std::vector<std::string>& modes, int repeat) {
  // Every file before any output: a missing one is an error, not a shorter table.
  std::vector<std::pair<const DevGraph*, Se2GraphFile>> files;
  for (const DevGraph& g : kGraphs) {
    if (std::find(graphs.begin(), graphs.end(), g.name) == graphs.end()) continue;
    absl::StatusOr<std::filesystem::path> path = testing::RealDataPath(g.path);
    absl::StatusOr<Se2GraphFile> file =
        path.ok() ? ReadSe2GraphFile(path->string()) : absl::StatusOr<Se2GraphFile>(path.status());
    if (!file.ok()) {
      std::fprintf(stderr, "robust_graphs_bench: %s\n", file.status().ToString().c_str());
      return 1;
    }
    files.emplace_back(&g, *std::move(file));
  }
  nlohmann::ordered_json rows = nlohmann::ordered_json::array();
  for (const auto& [graph, file] : files) {
    const Se2Problem& problem = file.problem;
    Se2OptimizerResult clean;
    double clean_ms = 1e300;
    for (int i = 0; i < std::max(repeat, 2); ++i) {  // The first also warms the caches.
      absl::StatusOr<Se2OptimizerResult> solved = OptimizeSe2(problem);
      if (!solved.ok()) {
        std::fprintf(stderr, "robust_graphs_bench: %s\n", solved.status().ToString().c_str());
        return 1;
      }
      clean_ms = std::min(clean_ms, solved->summary.solve_seconds * 1e3);
      clean = *std::move(solved);
    }
    for (int count : counts) {
      for (const std::string& mode : count == 0 ? std::vector<std::string>{"none"} : modes) {
        std::fprintf(stderr, "robust_graphs_bench: %s, %d false loops (%s)\n", graph->name, count,
                     mode.c_str());
        InjectedProblem injected{problem, {}};
        if (count > 0) {
          FalseLoopOptions inject;
          // --modes is checked against these names (FalseLoopModeName's).
          for (auto m : {FalseLoopOptions::Mode::kRandom, FalseLoopOptions::Mode::kLocal,
                         FalseLoopOptions::Mode::kGrouped}) {
            if (FalseLoopModeName(m) == mode) inject.mode = m;
          }
          inject.count = count;
          absl::StatusOr<InjectedProblem> made = InjectFalseLoops(problem, inject);
          if (!made.ok()) {
            std::fprintf(stderr, "robust_graphs_bench: %s\n", made.status().ToString().c_str());
            return 1;
          }
          injected = *std::move(made);
        }
        nlohmann::ordered_json row = {{"graph", graph->name},
                                      {"nodes", problem.num_nodes()},
                                      {"false_loops", count},
                                      {"mode", mode},
                                      {"clean_solve_ms", JsonNumber(clean_ms)}};
        row.update(RunOne(problem, clean, clean_ms, injected, repeat));
        rows.push_back(std::move(row));
      }
    }
  }
  const nlohmann::ordered_json out = {
      {"benchmark", "robust_graphs_bench"}, {"repeat", repeat}, {"rows", std::move(rows)}};
  std::printf("%s\n", DumpJson(out, 1).c_str());
  return 0;
}

}  // namespace
}  // namespace loopmap

int main(int argc, char** argv) {
  std::vector<std::string> names;
  for (const loopmap::DevGraph& g : loopmap::kGraphs) names.push_back(g.name);
  std::vector<std::string> graphs = names;
  std::vector<int> counts = {0, 1000};
  std::vector<std::string> modes = {"random", "local", "grouped"};
  int repeat = 1;
  CLI::App app(
      "loopmap optimize --robust on every 2-D dev pose graph, as given and with seeded false "
      "loops, against the clean solve",
      "robust_graphs_bench");
  app.add_option("--graphs", graphs, "graphs, comma-separated")
      ->delimiter(',')
      ->check(CLI::IsMember(names))
      ->default_str("all");
  app.add_option("--counts", counts, "false loops injected, comma-separated (0: as given)")
      ->delimiter(',')
      ->check(loopmap::AtLeast(0))
      ->capture_default_str();
  app.add_option("--modes", modes, "false-loop placements, comma-separated")
      ->delimiter(',')
      ->check(CLI::IsMember({"random", "local", "grouped"}))
      ->capture_default_str();
  app.add_option("--repeat", repeat, "runs of each solve; the fastest is reported")
      ->check(loopmap::AtLeast(1))
      ->capture_default_str();
  if (std::optional<int> exit_code = loopmap::ParseBenchFlags(app, argc, argv)) {
    return *exit_code;
  }
  return loopmap::Run(graphs, counts, modes, repeat);
}
