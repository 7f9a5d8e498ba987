// pose_graph_bench: loopmap's SE(2) optimiser against a plain Ceres solve of
// the same g2o-convention problem, in the same run, on the standard graphs.
//
//   pose_graph_bench [--repeats N] [--data DIR] [--only NAME]
//                    [--function_tolerance F] [--threads T]   (loopmap's options)
//
// For each dataset (intel, M3500 from carlone, city10000, manhattan from
// se-sync) and each solver it prints, as one JSON document on stdout:
// initial/final chi2, relative gap to the known optimum, iterations, and the
// median wall time over N repeats of (a) ceres::Solve only and (b) building the
// problem + solving. All solvers start from the same spanning-tree guess.
//
//   loopmap            Se2Optimizer defaults (analytic Jacobian, LM with
//                      initial trust radius 1e12, SuiteSparse, tight tolerances)
//   loopmap_eigen      the same with Eigen's sparse Cholesky
//   loopmap_gauss_newton  Se2GaussNewton (se2_gauss_newton.h): Ceres' LM
//                      iterates with an analytic Jacobian, the normal equations
//                      built in place and Eigen's simplicial LDL^T, no Ceres
//                      set-up; solve_ms includes its one symbolic analysis
//   ceres_default      AutoDiffCostFunction of Se2EdgeResidual, default
//                      ceres::Solver::Options (LM, radius 1e4, tolerances 1e-6)
//   ceres_tuned        the same with initial_trust_region_radius 1e12
//   optimize_default   OptimizeSe2 with default options: what `loopmap
//                      optimize` and the server's batch solve run
//                      (Se2GaussNewton); timed from the call, initial guess
//                      included, so set-up and solve are one number
//   optimize_ceres     the same with backend kCeres (the Ceres path)
//
// "ratio_vs_*" = that solver's median solve time / loopmap's.
// "optimize_speedup_vs_ceres" = optimize_ceres' median time / optimize_default's;
// "optimize_max_position_difference_m" between their solutions.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "base/json_number.h"
#include "ceres/ceres.h"
#include "client/graph_io/se2_graph_io.h"
#include "core/graph/optimizer/se2_edge_cost.h"
#include "core/graph/optimizer/se2_gauss_newton.h"
#include "core/graph/optimizer/se2_optimizer.h"
#include "tests/testing/real_data.h"
#include "tools/flags.h"

namespace loopmap {
namespace {

struct Dataset {
  const char* name;
  const char* path;  // Relative to the data root.
  double optimum_chi2;
};

constexpr Dataset kDatasets[] = {
    {"intel", "pose-graphs/se-sync/intel.g2o", 45.004696},
    {"M3500", "pose-graphs/carlone/input_M3500_g2o.g2o", 137.912951},
    {"city10000", "pose-graphs/se-sync/city10000.g2o", 511.985164},
    {"manhattan", "pose-graphs/se-sync/manhattan.g2o", 3549.036796},
};

struct Run {
  double solve_s = 0, total_s = 0, initial_chi2 = 0, final_chi2 = 0;
  int iterations = 0;
  std::string termination;
};

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

Run RunLoopmap(const Se2Problem& problem, const Se2OptimizerOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  auto optimizer = Se2Optimizer::Create(problem, options);
  if (!optimizer.ok()) {
    std::fprintf(stderr, "%s\n", std::string(optimizer.status().message()).c_str());
    std::exit(1);
  }
  const Se2OptimizerSummary s = (*optimizer)->Solve();
  Run run;
  run.total_s = Seconds(start);
  run.solve_s = s.solve_seconds;
  run.initial_chi2 = s.initial_chi2;
  run.final_chi2 = s.final_chi2;
  run.iterations = s.iterations;
  run.termination = s.termination;
  return run;
}

// Se2GaussNewton over every edge from `initial` with Se2Optimizer's
// tolerances, node 0 held; one analysis, as a first solve has.
Run RunGaussNewton(const Se2Problem& problem, const std::vector<Pose2>& initial,
                   const Se2OptimizerOptions& tolerances) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<int> active(problem.edges.size());
  for (size_t k = 0; k < active.size(); ++k) active[k] = static_cast<int>(k);
  std::vector<bool> held(initial.size(), false);
  held[0] = true;
  const Se2GaussNewtonOptions options = Se2GaussNewtonOptions::From(tolerances);
  std::vector<Pose2> poses = initial;
  Se2GaussNewton solver;
  const auto solve_start = std::chrono::steady_clock::now();
  absl::StatusOr<Se2GaussNewtonSummary> s =
      solver.Solve(problem.edges, active, held, options, &poses);
  Run run;
  run.solve_s = Seconds(solve_start);
  run.total_s = Seconds(start);
  if (!s.ok()) {
    std::fprintf(stderr, "%s\n", std::string(s.status().message()).c_str());
    std::exit(1);
  }
  run.initial_chi2 = s->initial_chi2;
  run.final_chi2 = Se2Chi2(problem, poses);
  run.iterations = s->iterations;
  run.termination = s->converged ? "CONVERGENCE" : "NO_CONVERGENCE";
  return run;
}

// OptimizeSe2 end to end, as a user calls it; `poses` receives the solution.
Run RunOptimize(const Se2Problem& problem, const Se2OptimizerOptions& options,
                std::vector<Pose2>* poses) {
  const auto start = std::chrono::steady_clock::now();
  absl::StatusOr<Se2OptimizerResult> result = OptimizeSe2(problem, options);
  Run run;
  run.total_s = Seconds(start);
  run.solve_s = run.total_s;
  if (!result.ok()) {
    std::fprintf(stderr, "%s\n", std::string(result.status().message()).c_str());
    std::exit(1);
  }
  run.initial_chi2 = result->summary.initial_chi2;
  run.final_chi2 = result->summary.final_chi2;
  run.iterations = result->summary.iterations;
  run.termination = result->summary.termination;
  *poses = std::move(result->poses);
  return run;
}

double MaxPositionDifference(const std::vector<Pose2>& a, const std::vector<Pose2>& b) {
  double max_m = 0;
  for (size_t k = 0; k < a.size() && k < b.size(); ++k) {
    max_m = std::max(max_m, std::hypot(a[k].x - b[k].x, a[k].y - b[k].y));
  }
  return max_m;
}

// Plain Ceres: autodiff residual, one 3-vector per pose, node 0 constant.
Run RunPlainCeres(const Se2Problem& problem, const std::vector<Pose2>& initial,
                  double initial_trust_radius) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<std::array<double, 3>> x(initial.size());
  for (size_t k = 0; k < initial.size(); ++k) x[k] = {initial[k].x, initial[k].y, initial[k].theta};
  ceres::Problem ceres_problem;
  for (const Se2Edge& e : problem.edges) {
    ceres_problem.AddResidualBlock(Se2EdgeResidual::Create(e), nullptr, x[e.from.value()].data(),
                                   x[e.to.value()].data());
  }
  ceres_problem.SetParameterBlockConstant(x[0].data());
  ceres::Solver::Options options;
  options.initial_trust_region_radius = initial_trust_radius;
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  const auto solve_start = std::chrono::steady_clock::now();
  ceres::Solve(options, &ceres_problem, &summary);
  Run run;
  run.solve_s = Seconds(solve_start);
  run.total_s = Seconds(start);
  std::vector<Pose2> poses(x.size());
  for (size_t k = 0; k < x.size(); ++k) poses[k] = {x[k][0], x[k][1], x[k][2]};
  run.initial_chi2 = Se2Chi2(problem, initial);
  run.final_chi2 = Se2Chi2(problem, poses);
  run.iterations = static_cast<int>(summary.iterations.size()) - 1;
  run.termination = ceres::TerminationTypeToString(summary.termination_type);
  return run;
}

// Median by solve time over `repeats` runs.
Run Median(int repeats, const std::function<Run()>& once) {
  std::vector<Run> runs;
  for (int r = 0; r < repeats; ++r) runs.push_back(once());
  std::sort(runs.begin(), runs.end(),
            [](const Run& a, const Run& b) { return a.solve_s < b.solve_s; });
  Run median = runs[runs.size() / 2];
  std::vector<double> totals;
  for (const Run& r : runs) totals.push_back(r.total_s);
  std::sort(totals.begin(), totals.end());
  median.total_s = totals[totals.size() / 2];
  return median;
}

nlohmann::ordered_json RunJson(const Run& run, double optimum) {
  return {{"solve_ms", JsonNumber(run.solve_s * 1e3)},
          {"setup_and_solve_ms", JsonNumber(run.total_s * 1e3)},
          {"iterations", run.iterations},
          {"initial_chi2", JsonNumber(run.initial_chi2)},
          {"final_chi2", JsonNumber(run.final_chi2)},
          {"relative_gap", JsonNumber((run.final_chi2 - optimum) / optimum)},
          {"termination", run.termination}};
}

// /proc/loadavg's three averages ({-1, 0, 0} if unreadable, {0, 0, 0} if absent).
nlohmann::ordered_json LoadAverages() {
  double load[3] = {0, 0, 0};
  if (FILE* f = std::fopen("/proc/loadavg", "r")) {
    if (std::fscanf(f, "%lf %lf %lf", &load[0], &load[1], &load[2]) != 3) load[0] = -1;
    std::fclose(f);
  }
  return {load[0], load[1], load[2]};
}

// `relative` under --data when given, else under LOOPMAP_DATA; NOT_FOUND
// naming the missing path.
absl::StatusOr<std::filesystem::path> DatasetPath(const std::string& root, const char* relative) {
  if (root.empty()) return testing::RealDataPath(relative);
  std::filesystem::path path = std::filesystem::path(root) / relative;
  if (!std::filesystem::exists(path)) {
    return absl::NotFoundError(absl::StrCat("--data ", root, " has no ", relative));
  }
  return path;
}

int Main(int argc, char** argv) {
  int repeats = 5;
  std::string root;  // Empty: LOOPMAP_DATA.
  std::string only;
  double ftol = Se2OptimizerOptions{}.function_tolerance;
  int threads = 1;
  CLI::App app(
      "SE(2) pose-graph optimisation on the standard graphs: loopmap's optimiser beside a plain "
      "Ceres solve of the same problem",
      "pose_graph_bench");
  app.add_option("--repeats", repeats, "solves per dataset and solver; the median is reported")
      ->check(AtLeast(1))
      ->capture_default_str();
  app.add_option("--data", root, "data root instead of LOOPMAP_DATA")->default_str("$LOOPMAP_DATA");
  app.add_option("--only", only, "only the dataset of this name");
  app.add_option("--function_tolerance", ftol, "Ceres function tolerance")
      ->check(AtLeast(0))
      ->capture_default_str();
  app.add_option("--threads", threads, "Ceres threads")->check(AtLeast(1))->capture_default_str();
  if (std::optional<int> exit_code = ParseBenchFlags(app, argc, argv)) return *exit_code;
  // Every dataset's file before any output: a missing one is an error, not a
  // shorter report.
  std::vector<std::pair<const Dataset*, std::filesystem::path>> runs;
  for (const Dataset& d : kDatasets) {
    if (!only.empty() && only != d.name) continue;
    absl::StatusOr<std::filesystem::path> path = DatasetPath(root, d.path);
    if (!path.ok()) {
      std::fprintf(stderr, "pose_graph_bench: %s\n", path.status().ToString().c_str());
      return 1;
    }
    runs.emplace_back(&d, *std::move(path));
  }
  nlohmann::ordered_json out = {{"benchmark", "pose_graph_bench"},
                                {"repeats", repeats},
                                {"loadavg_at_start", LoadAverages()}};
  nlohmann::ordered_json datasets = nlohmann::ordered_json::array();
  for (const auto& [dataset, path] : runs) {
    const Dataset& d = *dataset;
    absl::StatusOr<Se2GraphFile> graph = ReadSe2GraphFile(path.string());
    if (!graph.ok()) {
      std::fprintf(stderr, "%s\n", std::string(graph.status().message()).c_str());
      return 1;
    }
    const Se2Problem& problem = graph->problem;
    const std::vector<Pose2> initial = InitialSe2Poses(problem, Se2Initialization::kSpanningTree);

    Se2OptimizerOptions ours;
    ours.function_tolerance = ftol;
    ours.num_threads = threads;
    Se2OptimizerOptions ours_eigen = ours;
    ours_eigen.sparse_library = Se2OptimizerOptions::SparseLibrary::kEigenSparse;
    const Run a = Median(repeats, [&] { return RunLoopmap(problem, ours); });
    const Run b = Median(repeats, [&] { return RunLoopmap(problem, ours_eigen); });
    const Run g = Median(repeats, [&] { return RunGaussNewton(problem, initial, ours); });
    const Run c = Median(repeats, [&] { return RunPlainCeres(problem, initial, 1e4); });
    const Run e = Median(repeats, [&] { return RunPlainCeres(problem, initial, 1e12); });
    Se2OptimizerOptions user_ceres = ours;
    user_ceres.backend = Se2OptimizerOptions::Backend::kCeres;
    std::vector<Pose2> default_poses, ceres_poses;
    const Run u = Median(repeats, [&] { return RunOptimize(problem, ours, &default_poses); });
    const Run v = Median(repeats, [&] { return RunOptimize(problem, user_ceres, &ceres_poses); });

    datasets.push_back({{"name", d.name},
                        {"nodes", problem.num_nodes()},
                        {"edges", problem.edges.size()},
                        {"optimum_chi2", d.optimum_chi2},
                        {"initialisation", "tree"},
                        {"solvers",
                         {{"loopmap", RunJson(a, d.optimum_chi2)},
                          {"loopmap_eigen", RunJson(b, d.optimum_chi2)},
                          {"loopmap_gauss_newton", RunJson(g, d.optimum_chi2)},
                          {"ceres_default", RunJson(c, d.optimum_chi2)},
                          {"ceres_tuned", RunJson(e, d.optimum_chi2)},
                          {"optimize_default", RunJson(u, d.optimum_chi2)},
                          {"optimize_ceres", RunJson(v, d.optimum_chi2)}}},
                        // A solve too fast for the clock makes a ratio null (JsonNumber).
                        {"ratio_vs_ceres_default", JsonNumber(c.solve_s / a.solve_s)},
                        {"ratio_vs_ceres_tuned", JsonNumber(e.solve_s / a.solve_s)},
                        {"gauss_newton_ratio_vs_ceres_tuned", JsonNumber(e.solve_s / g.solve_s)},
                        {"optimize_speedup_vs_ceres", JsonNumber(v.total_s / u.total_s)},
                        {"optimize_max_position_difference_m",
                         JsonNumber(MaxPositionDifference(default_poses, ceres_poses))}});
  }
  out["datasets"] = std::move(datasets);
  out["loadavg_at_end"] = LoadAverages();
  std::printf("%s\n", DumpJson(out, 2).c_str());
  return 0;
}

}  // namespace
}  // namespace loopmap

int main(int argc, char** argv) { return loopmap::Main(argc, argv); }
