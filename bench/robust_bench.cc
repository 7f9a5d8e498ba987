// Robust back end on M3500 (carlone) with seeded false loops: each
// configuration (RejectOutlierLoops with DCS or GNC-TLS, a kernel alone)
// against the plain least-squares solve of the SAME graph and of the clean
// graph in the same run. Prints one JSON object. Data from LOOPMAP_DATA.
//   robust_bench [--counts 10,100,1000]   (default 10,100,1000)
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "client/graph_io/se2_graph_io.h"
#include "core/graph/optimizer/false_loop_injector.h"
#include "core/graph/optimizer/outlier_rejection.h"
#include "core/graph/optimizer/robust_se2_solver.h"

namespace loopmap {
namespace {

double Rmse(const std::vector<Pose2>& a, const std::vector<Pose2>& b) {
  double s = 0;
  for (size_t k = 0; k < a.size(); ++k) s += std::pow(Distance(a[k], b[k]), 2);
  return std::sqrt(s / a.size());
}

int Run(const std::vector<int>& counts) {
  const char* root = std::getenv("LOOPMAP_DATA");
  const std::string path =
      std::string(root ? root : "../shared/data") + "/pose-graphs/carlone/input_M3500_g2o.g2o";
  absl::StatusOr<Se2GraphFile> graph = ReadSe2GraphFile(path);
  if (!graph.ok()) {
    std::fprintf(stderr, "%s\n", std::string(graph.status().message()).c_str());
    return 1;
  }
  OptimizeSe2(graph->problem);  // Warm-up.
  absl::StatusOr<Se2OptimizerResult> clean = OptimizeSe2(graph->problem);
  const double clean_ms = clean->summary.solve_seconds * 1e3;
  std::printf("{\"dataset\": \"M3500\", \"clean_solve_ms\": %.2f, \"runs\": [\n", clean_ms);
  bool first = true;
  const char* modes[] = {"", "random", "local", "grouped"};
  for (int mode = 1; mode <= 3; ++mode) {
    for (int count : counts) {
      FalseLoopOptions inject;
      inject.mode = static_cast<FalseLoopOptions::Mode>(mode);
      inject.count = count;
      absl::StatusOr<InjectedProblem> injected = InjectFalseLoops(graph->problem, inject);
      if (!injected.ok()) return 1;
      absl::StatusOr<Se2OptimizerResult> plain = OptimizeSe2(injected->problem);
      for (RobustKernel kernel : {RobustKernel::kDcs, RobustKernel::kGncTls}) {
        OutlierRejectionOptions options;
        options.robust.kernel = kernel;
        if (kernel == RobustKernel::kGncTls) options.robust.kernel_width = 16.27;
        absl::StatusOr<OutlierRejectionResult> r = RejectOutlierLoops(injected->problem, options);
        if (!r.ok()) return 1;
        int false_accepted = 0, true_loops = 0, true_kept = 0;
        for (int k : injected->injected) false_accepted += r->keep[k] ? 1 : 0;
        for (size_t k = 0; k < graph->problem.edges.size(); ++k) {
          if (IsOdometryEdge(graph->problem.edges[k])) continue;
          ++true_loops;
          true_kept += r->keep[k] ? 1 : 0;
        }
        std::printf(
            "%s  {\"mode\": \"%s\", \"false_loops\": %d, \"config\": \"gate+%s\", "
            "\"rmse_to_clean_m\": %.5f, \"false_accepted\": %d, \"true_kept_pct\": %.2f, "
            "\"total_ms\": %.2f, \"x_clean_solve\": %.2f, \"plain_ls_rmse_m\": %.4f, "
            "\"plain_ls_ms\": %.2f}",
            first ? "" : ",\n", modes[mode], count, std::string(RobustKernelName(kernel)).c_str(),
            Rmse(r->poses, clean->poses), false_accepted, 100.0 * true_kept / true_loops,
            r->total_seconds * 1e3, r->total_seconds * 1e3 / clean_ms,
            Rmse(plain->poses, clean->poses), plain->summary.solve_seconds * 1e3);
        first = false;
      }
    }
  }
  std::printf("\n]}\n");
  return 0;
}

}  // namespace
}  // namespace loopmap

int main(int argc, char** argv) {
  std::vector<int> counts = {10, 100, 1000};
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::strcmp(argv[i], "--counts") == 0) {
      counts.clear();
      for (char* p = std::strtok(argv[i + 1], ","); p != nullptr; p = std::strtok(nullptr, ",")) {
        counts.push_back(std::atoi(p));
      }
    }
  }
  return loopmap::Run(counts);
}
