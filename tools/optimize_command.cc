// loopmap optimize FILE [--gt FILE] [--json] [--init tree|file|odometry]
//                       [--solver gauss-newton|ceres] [--robust]
//                       [-o FILE.g2o] [--picture FILE.png]
//
// Offline SE(2) optimisation of a g2o or TORO file with loopmap's optimiser
// (no server). Prints initial/final chi2 (g2o's convention), iterations and
// solve time. --solver picks the backend of the plain solve (default
// gauss-newton: Ceres' Levenberg-Marquardt iterates without Ceres' set-up,
// se2_optimizer.h; ceres: Ceres itself). -o writes the solution as g2o (the
// vertices at their optimised poses, the edges the solve kept, FIX lines for
// the gauge), as g2o's own tool does; the input file is never touched. With
// --gt, the trajectory error of the initial guess and of the
// result against ground truth. Two errors are reported, each the RMSE of
// positions over the nodes that have truth:
//   anchored  both trajectories expressed relative to their first pose (how
//             loopmap anchors a map; shows drift with nothing fitted);
//   aligned   after the least-squares rigid 2-D alignment (rotation +
//             translation, no scale; Umeyama) of the estimate onto the truth:
//             the usual ATE.
// Ground truth may be a g2o/TORO file with vertices (matched by vertex id), a
// file of "x y theta" lines (line k = vertex k; Vertigo's
// groundTruth_nodes.dat), or of "id x y theta" lines (Vertigo's
// groundTruth_poses.txt).
//
// --robust decides every loop edge first (RejectOutlierLoops, its default
// incremental method: outlier_rejection.h) and reports the solution over the
// loops it keeps, with how many it rejected and where; --json lists each
// rejected loop by its file ids with the reason, and -o writes only the kept
// loops. For files whose loops may be false (Bicocca's at a low threshold, a
// front end's raw output); --init and --solver do not apply (its solves are
// outlier_rejection.h's). --picture FILE.png draws the solution, kept loops
// green and rejected ones red.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "base/status_macros.h"
#include "client/graph_io/se2_graph_io.h"
#include "core/graph/optimizer/outlier_rejection.h"
#include "core/graph/optimizer/robust_se2_solver.h"
#include "core/graph/optimizer/se2_initialization.h"
#include "core/graph/optimizer/se2_optimizer.h"
#include "nlohmann/json.hpp"
#include "tools/commands.h"
#include "tools/map_render.h"

namespace loopmap {
namespace {

using TruthById = absl::flat_hash_map<int64_t, Pose2>;

// "x y theta" or "id x y theta" lines; nullopt if the text is not such a table.
std::optional<TruthById> ParsePoseTable(const std::string& text) {
  TruthById truth;
  int64_t line_index = 0;
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    std::vector<absl::string_view> tokens =
        absl::StrSplit(line, absl::ByAnyChar(" \t\r"), absl::SkipEmpty());
    if (tokens.empty()) continue;
    std::vector<double> v(tokens.size());
    for (size_t k = 0; k < tokens.size(); ++k) {
      if (!absl::SimpleAtod(tokens[k], &v[k])) return std::nullopt;
    }
    if (tokens.size() == 3) {
      truth[line_index] = {v[0], v[1], v[2]};
    } else if (tokens.size() == 4) {
      truth[static_cast<int64_t>(v[0])] = {v[1], v[2], v[3]};
    } else {
      return std::nullopt;
    }
    ++line_index;
  }
  return truth;
}

absl::StatusOr<TruthById> ReadTruth(const std::string& path) {
  LM_ASSIGN_OR_RETURN(std::string text, ReadTextFile(path));
  if (std::optional<TruthById> table = ParsePoseTable(text)) return *std::move(table);
  LM_ASSIGN_OR_RETURN(Se2GraphFile graph, ParseSe2Graph(text, path));
  if (!graph.has_vertices) {
    return absl::InvalidArgumentError(absl::StrFormat("%s: ground truth has no vertices", path));
  }
  TruthById truth;
  for (size_t k = 0; k < graph.file_ids.size(); ++k) {
    truth[graph.file_ids[k]] = graph.problem.poses[k];
  }
  return truth;
}

struct TrajectoryErrors {
  int compared = 0;
  double anchored_rmse_m = 0;
  double aligned_rmse_m = 0;
};

TrajectoryErrors Compare(const std::vector<Pose2>& estimate, const std::vector<int64_t>& ids,
                         const TruthById& truth) {
  std::vector<Eigen::Vector2d> est, gt, est_anchored, gt_anchored;
  std::optional<Pose2> est_first, gt_first;
  for (size_t k = 0; k < estimate.size(); ++k) {
    auto it = truth.find(ids[k]);
    if (it == truth.end()) continue;
    if (!est_first) {
      est_first = estimate[k];
      gt_first = it->second;
    }
    est.emplace_back(estimate[k].x, estimate[k].y);
    gt.emplace_back(it->second.x, it->second.y);
    const Pose2 a = Between(*est_first, estimate[k]);
    const Pose2 b = Between(*gt_first, it->second);
    est_anchored.emplace_back(a.x, a.y);
    gt_anchored.emplace_back(b.x, b.y);
  }
  TrajectoryErrors out;
  out.compared = static_cast<int>(est.size());
  if (est.empty()) return out;
  double sum = 0;
  for (size_t k = 0; k < est.size(); ++k) sum += (est_anchored[k] - gt_anchored[k]).squaredNorm();
  out.anchored_rmse_m = std::sqrt(sum / est.size());
  // Umeyama without scale: R = argmax tr(R^T C), C = sum (g - g_mean)(e - e_mean)^T.
  Eigen::Vector2d e_mean = Eigen::Vector2d::Zero(), g_mean = Eigen::Vector2d::Zero();
  for (size_t k = 0; k < est.size(); ++k) {
    e_mean += est[k];
    g_mean += gt[k];
  }
  e_mean /= est.size();
  g_mean /= est.size();
  double sxx = 0, sxy = 0;  // tr and skew parts of the cross-covariance.
  for (size_t k = 0; k < est.size(); ++k) {
    const Eigen::Vector2d e = est[k] - e_mean, g = gt[k] - g_mean;
    sxx += e.x() * g.x() + e.y() * g.y();
    sxy += e.x() * g.y() - e.y() * g.x();
  }
  const double angle = std::atan2(sxy, sxx);
  Eigen::Matrix2d R;
  R << std::cos(angle), -std::sin(angle), std::sin(angle), std::cos(angle);
  sum = 0;
  for (size_t k = 0; k < est.size(); ++k) {
    sum += (R * (est[k] - e_mean) - (gt[k] - g_mean)).squaredNorm();
  }
  out.aligned_rmse_m = std::sqrt(sum / est.size());
  return out;
}

nlohmann::json ErrorsJson(const TrajectoryErrors& before, const TrajectoryErrors& after) {
  return {{"compared", after.compared},
          {"initial_anchored_rmse_m", before.anchored_rmse_m},
          {"initial_aligned_rmse_m", before.aligned_rmse_m},
          {"anchored_rmse_m", after.anchored_rmse_m},
          {"aligned_rmse_m", after.aligned_rmse_m}};
}

void PrintErrors(const TrajectoryErrors& before, const TrajectoryErrors& after) {
  std::printf(
      "trajectory RMSE over %d poses: anchored at first pose %.4f m (initial %.4f m), "
      "rigidly aligned %.4f m (initial %.4f m)\n",
      after.compared, after.anchored_rmse_m, before.anchored_rmse_m, after.aligned_rmse_m,
      before.aligned_rmse_m);
}

// A solution as a map picture: odometry, loops the solve kept (kept[k]) as
// accepted closures, the others as rejected closures.
absl::Status RenderSolution(const Se2GraphFile& graph, const std::vector<Pose2>& poses,
                            const std::vector<bool>& kept, const std::string& title,
                            const std::string& png) {
  FullGraph picture;
  for (size_t k = 0; k < poses.size(); ++k) {
    v1::GraphNode& node = picture.nodes.emplace_back();
    node.set_id(static_cast<int64_t>(k));
    node.mutable_pose()->set_x(poses[k].x);
    node.mutable_pose()->set_y(poses[k].y);
    node.mutable_pose()->set_theta(poses[k].theta);
  }
  std::vector<v1::Closure> loops;
  for (size_t k = 0; k < graph.problem.edges.size(); ++k) {
    const Se2Edge& edge = graph.problem.edges[k];
    if (IsOdometryEdge(edge)) {
      v1::GraphEdge& drawn = picture.edges.emplace_back();
      drawn.set_from(edge.from.value());
      drawn.set_to(edge.to.value());
      drawn.set_kind(v1::EDGE_KIND_ODOMETRY);
      continue;
    }
    v1::Closure& loop = loops.emplace_back();
    loop.set_query_node(std::max(edge.from.value(), edge.to.value()));
    loop.set_matched_node(std::min(edge.from.value(), edge.to.value()));
    loop.set_state(kept[k] ? v1::CLOSURE_STATE_ACCEPTED : v1::CLOSURE_STATE_REJECTED);
  }
  MapRenderOptions options;
  options.title = title;
  return RenderMapPng(picture, loops, options, png);
}

// -o: the file's graph with only the kept edges, at `poses`.
absl::Status WriteSolution(const Se2GraphFile& graph, const std::vector<Pose2>& poses,
                           const std::vector<bool>& kept, const std::string& path) {
  Se2GraphFile solution;
  solution.file_ids = graph.file_ids;
  solution.has_vertices = true;
  solution.problem.fixed = graph.problem.fixed;
  solution.problem.poses = poses;
  for (size_t k = 0; k < graph.problem.edges.size(); ++k) {
    if (kept[k]) solution.problem.edges.push_back(graph.problem.edges[k]);
  }
  return WriteSe2GraphFile(path, solution, poses, Se2FileFormat::kG2o);
}

// Where the results go besides stdout; empty: nowhere.
struct OutputFiles {
  std::string solution;  // -o FILE.g2o
  std::string picture;   // --picture FILE.png
};

absl::Status WriteOutputs(const std::string& path, const Se2GraphFile& graph,
                          const std::vector<Pose2>& poses, const std::vector<bool>& kept,
                          const std::string& title, const OutputFiles& out) {
  if (!out.solution.empty()) LM_RETURN_IF_ERROR(WriteSolution(graph, poses, kept, out.solution));
  if (!out.picture.empty()) {
    LM_RETURN_IF_ERROR(RenderSolution(
        graph, poses, kept,
        absl::StrFormat("%s: %s", std::filesystem::path(path).filename().string(), title),
        out.picture));
  }
  return absl::OkStatus();
}

// --robust: the loops decided, then the solution over the kept ones. The
// initial guess the errors compare against is chained odometry.
absl::Status RunRobust(const std::string& path, const Se2GraphFile& graph,
                       const std::optional<TruthById>& truth, bool json, const OutputFiles& out) {
  const auto start = std::chrono::steady_clock::now();
  LM_ASSIGN_OR_RETURN(OutlierRejectionResult r, RejectOutlierLoops(graph.problem));
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  std::vector<const LoopVerdict*> rejected;
  std::vector<bool> kept(graph.problem.edges.size(), true);
  for (const LoopVerdict& v : r.verdicts) {
    if (v.kept) continue;
    rejected.push_back(&v);
    kept[static_cast<size_t>(v.edge)] = false;
  }
  std::optional<TrajectoryErrors> before, after;
  if (truth) {
    before = Compare(InitialSe2Poses(graph.problem, Se2Initialization::kOdometry), graph.file_ids,
                     *truth);
    after = Compare(r.poses, graph.file_ids, *truth);
  }
  LM_RETURN_IF_ERROR(
      WriteOutputs(path, graph, r.poses, kept,
                   absl::StrFormat("%d loops kept, %zu rejected", r.kept, rejected.size()), out));
  auto file_id = [&](NodeId node) { return graph.file_ids[static_cast<size_t>(node.value())]; };
  if (json) {
    nlohmann::json list = nlohmann::json::array();
    for (const LoopVerdict* v : rejected) {
      const Se2Edge& edge = graph.problem.edges[static_cast<size_t>(v->edge)];
      list.push_back({{"from", file_id(edge.from)},
                      {"to", file_id(edge.to)},
                      {"stage", std::string(LoopStageName(v->stage))},
                      {"reason", v->reason},
                      {"chi2", v->chi2},
                      {"error_m", v->error_m}});
    }
    nlohmann::json j = {{"file", path},
                        {"nodes", graph.problem.num_nodes()},
                        {"edges", graph.problem.edges.size()},
                        {"loops", r.loops},
                        {"kept", r.kept},
                        {"rejected", rejected.size()},
                        {"quarantined", r.quarantined},
                        {"final_chi2", r.final_chi2},
                        {"total_ms", ms},
                        {"rejected_loops", std::move(list)}};
    if (after) j["trajectory_error"] = ErrorsJson(*before, *after);
    std::cout << j.dump(2) << "\n";
    return absl::OkStatus();
  }
  std::printf("%s: %d nodes, %zu edges, %d loops\n", path.c_str(), graph.problem.num_nodes(),
              graph.problem.edges.size(), r.loops);
  std::printf(
      "robust: %d loops kept, %zu rejected (%d by the gate, %d by the walk, %d quarantined); "
      "chi2 over the kept edges %.6f; %.1f ms\n",
      r.kept, rejected.size(), r.gate_rejected, r.incremental_rejected, r.quarantined, r.final_chi2,
      ms);
  constexpr size_t kListed = 10;
  for (size_t k = 0; k < std::min(rejected.size(), kListed); ++k) {
    const Se2Edge& edge = graph.problem.edges[static_cast<size_t>(rejected[k]->edge)];
    std::printf("  rejected %lld -> %lld: %s\n", static_cast<long long>(file_id(edge.from)),
                static_cast<long long>(file_id(edge.to)), rejected[k]->reason.c_str());
  }
  if (rejected.size() > kListed) {
    std::printf("  ... and %zu more (--json lists them all)\n", rejected.size() - kListed);
  }
  if (after) PrintErrors(*before, *after);
  if (!out.solution.empty()) std::printf("solution written to %s\n", out.solution.c_str());
  return absl::OkStatus();
}

struct OptimizeFlags {
  std::string path;
  std::string gt;  // Empty: no ground truth.
  OutputFiles out;
  bool json = false;
  bool robust = false;
  Se2Initialization init = Se2Initialization::kSpanningTree;
  bool init_given = false;
  Se2OptimizerOptions::Backend solver = Se2OptimizerOptions::Backend::kGaussNewton;
  bool solver_given = false;
};

std::string_view BackendName(Se2OptimizerOptions::Backend backend) {
  return backend == Se2OptimizerOptions::Backend::kCeres ? "ceres" : "gauss-newton";
}

absl::Status RunOptimize(const OptimizeFlags& flags) {
  const std::string& path = flags.path;
  std::error_code ec_out, ec_in;
  if (!flags.out.solution.empty() &&
      std::filesystem::weakly_canonical(flags.out.solution, ec_out) ==
          std::filesystem::weakly_canonical(path, ec_in) &&
      !ec_out && !ec_in) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "optimize: -o %s is the input file; write the solution elsewhere", flags.out.solution));
  }
  LM_ASSIGN_OR_RETURN(Se2GraphFile graph, ReadSe2GraphFile(path));
  if (flags.robust) {
    if (flags.init_given) {
      return absl::InvalidArgumentError("optimize: --init does not apply with --robust");
    }
    if (flags.solver_given) {
      return absl::InvalidArgumentError("optimize: --solver does not apply with --robust");
    }
    std::optional<TruthById> truth;
    if (!flags.gt.empty()) {
      LM_ASSIGN_OR_RETURN(truth, ReadTruth(flags.gt));
    }
    return RunRobust(path, graph, truth, flags.json, flags.out);
  }
  Se2OptimizerOptions options;
  options.initialization = flags.init;
  options.backend = flags.solver;
  const std::vector<Pose2> initial = InitialSe2Poses(graph.problem, options.initialization);
  LM_ASSIGN_OR_RETURN(Se2OptimizerResult result, OptimizeSe2(graph.problem, options));
  const Se2OptimizerSummary& s = result.summary;

  std::optional<TrajectoryErrors> before, after;
  if (!flags.gt.empty()) {
    LM_ASSIGN_OR_RETURN(TruthById truth, ReadTruth(flags.gt));
    before = Compare(initial, graph.file_ids, truth);
    after = Compare(result.poses, graph.file_ids, truth);
    if (after->compared == 0) {
      return absl::InvalidArgumentError(
          absl::StrFormat("%s shares no vertex id with %s", flags.gt, path));
    }
  }
  LM_RETURN_IF_ERROR(WriteOutputs(path, graph, result.poses,
                                  std::vector<bool>(graph.problem.edges.size(), true),
                                  absl::StrFormat("chi2 %.6f", s.final_chi2), flags.out));
  if (flags.json) {
    nlohmann::json j = {{"file", path},
                        {"nodes", graph.problem.num_nodes()},
                        {"edges", graph.problem.edges.size()},
                        {"init", std::string(Se2InitializationName(options.initialization))},
                        {"solver", std::string(BackendName(options.backend))},
                        {"initial_chi2", s.initial_chi2},
                        {"final_chi2", s.final_chi2},
                        {"iterations", s.iterations},
                        {"solve_ms", s.solve_seconds * 1e3},
                        {"termination", s.termination}};
    if (after) j["trajectory_error"] = ErrorsJson(*before, *after);
    std::cout << j.dump(2) << "\n";
    return absl::OkStatus();
  }
  std::printf("%s: %d nodes, %zu edges, init %s, solver %s\n", path.c_str(),
              graph.problem.num_nodes(), graph.problem.edges.size(),
              std::string(Se2InitializationName(options.initialization)).c_str(),
              std::string(BackendName(options.backend)).c_str());
  std::printf("chi2 %.6f -> %.6f in %d iterations, %.1f ms (%s)\n", s.initial_chi2, s.final_chi2,
              s.iterations, s.solve_seconds * 1e3, s.termination.c_str());
  if (after) PrintErrors(*before, *after);
  if (!flags.out.solution.empty())
    std::printf("solution written to %s\n", flags.out.solution.c_str());
  return absl::OkStatus();
}

}  // namespace

void AddOptimizeCommand(CLI::App& parent, ChosenCommand& chosen) {
  auto flags = std::make_shared<OptimizeFlags>();
  CLI::App* command =
      parent.add_subcommand("optimize", "optimise a g2o/TORO file (no server needed)");
  command->add_option("FILE", flags->path, "g2o or TORO pose-graph file")->required();
  command->add_option("--gt", flags->gt,
                      "ground truth: a g2o/TORO file, \"x y theta\" or \"id x y theta\" lines");
  AddJsonFlag(*command, flags->json);
  CLI::Option* init = AddChoice(*command, "--init", flags->init,
                                {{"tree", Se2Initialization::kSpanningTree},
                                 {"file", Se2Initialization::kFromProblem},
                                 {"odometry", Se2Initialization::kOdometry}},
                                "initial guess (not with --robust)");
  CLI::Option* solver = AddChoice(*command, "--solver", flags->solver,
                                  {{"gauss-newton", Se2OptimizerOptions::Backend::kGaussNewton},
                                   {"ceres", Se2OptimizerOptions::Backend::kCeres}},
                                  "backend of the solve (default gauss-newton; not with --robust)");
  command->add_flag("--robust", flags->robust,
                    "decide every loop edge first (outlier rejection), then solve");
  command->add_option("-o,--output", flags->out.solution,
                      "write the solution as g2o: optimised vertices, kept edges");
  command->add_option("--picture", flags->out.picture,
                      "PNG of the solution, kept loops green, rejected red");
  command->callback([&chosen, flags, init, solver] {
    flags->init_given = init->count() > 0;
    flags->solver_given = solver->count() > 0;
    chosen.offline = [flags] { return RunOptimize(*flags); };
  });
}

}  // namespace loopmap
