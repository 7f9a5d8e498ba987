// The server's write path (PrepareKeyframe, ComputeKeyframeEdit,
// MapState::Apply: everything loopmapd does per keyframe but the gRPC and
// SQLite around it) fed a standard pose graph the way `loopmap import` feeds
// it: chained odometry, every loop edge a robot-proposed loop on its later
// keyframe. Each backend runs the same stream in the same process:
//   ceres        GraphBackend::kBatch, the warm-started batch solve of the
//                whole graph after every closure (the baseline; on
//                Se2GaussNewton, Ceres' iterates, as loopmapd by default);
//   incremental  GraphBackend::kIncremental, the iSAM2-style smoother kept
//                between closures (core/engine/incremental_backend.h);
//   relaxation   GraphBackend::kRelaxation, the paper's (opt-in: it does not
//                converge on these graphs).
// Prints per backend: closures accepted, the time of keyframes that closed a
// loop (p50 / p99 / max), of those that closed none but resumed an
// interrupted correction, and of the whole stream, and the chi2 of the file's
// own edges at the map's final poses next to the file's optimum (each edge's
// information reaches the map whole, as the keyframe's odometry covariance or
// the proposed loop's, so Ceres' map is the file's optimum; the incremental
// backend's is within its relinearization thresholds of it).
// Progress on stderr. Data from LOOPMAP_DATA.
//   server_backend_bench [--graph intel|M3500|city10000] [--limit N]
//                        [--backends ceres,incremental[,relaxation]]
//                        [--loops-per-keyframe N (default: the file's most, as
//                         loopmap import sets it)] [--settle N] [--settle-variables N]
//                        [--relinearize X (m and rad)] [--top-budget N]
//                        [--resume 0|1]
//   the last five set EngineOptions::incremental (incremental_backend.h).
// Default: intel and M3500, all nodes, ceres and incremental.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "base/json_number.h"
#include "bench/percentile.h"
#include "client/graph_io/graph_file_keyframes.h"
#include "client/graph_io/se2_graph_io.h"
#include "core/engine/engine_options.h"
#include "core/engine/keyframe_processor.h"
#include "core/engine/map_state.h"
#include "core/engine/prepare_keyframe.h"
#include "core/graph/optimizer/se2_optimizer.h"
#include "tests/testing/real_data.h"
#include "tools/flags.h"

namespace loopmap {
namespace {

struct Graph {
  const char* name;
  const char* path;  // Under LOOPMAP_DATA.
};

constexpr Graph kGraphs[] = {
    {"intel", "pose-graphs/se-sync/intel.g2o"},
    {"M3500", "pose-graphs/carlone/input_M3500_g2o.g2o"},
    {"city10000", "pose-graphs/se-sync/city10000.g2o"},
};

KeyframeInput Input(const GraphFileKeyframe& keyframe, size_t k) {
  KeyframeInput input;
  input.map = "bench";
  input.robot_id = "bench";
  input.seq = static_cast<int64_t>(k);
  input.stamp = static_cast<double>(k);
  input.T_odom_robot = keyframe.T_odom_robot;
  if (k > 0) {
    input.odometry_covariance.assign(keyframe.odometry_covariance.begin(),
                                     keyframe.odometry_covariance.end());
  }
  for (const GraphFileLoop& loop : keyframe.loops) {
    ProposedLoop proposed;
    proposed.matched_stamp = static_cast<double>(loop.matched);
    proposed.T_matched_query = loop.T_matched_query;
    proposed.covariance = loop.covariance;
    proposed.score = 1.0;
    proposed.source = "graph_file";
    input.proposed_loops.push_back(proposed);
  }
  return input;
}

struct Run {
  int closures = 0;
  std::vector<double> closure_ms;
  // Keyframes without a closure whose edit still moved poses: an interrupted
  // correction resumed (IncrementalBackendOptions::resume_settling).
  std::vector<double> resumed_ms;
  double total_s = 0;
  double chi2 = 0;  // Of the file's edges at the final map poses.
  bool ok = false;
};

Run Stream(const char* name, const std::vector<GraphFileKeyframe>& keyframes,
           const Se2Problem& prefix, GraphBackend backend,
           const IncrementalBackendOptions& incremental, int loops_per_keyframe) {
  Run run;
  EngineOptions options;
  options.backend = backend;
  options.incremental = incremental;
  options.proposed_loops.max_accepted_per_keyframe = loops_per_keyframe;
  MapState state(MapId(1), "bench", options.haar.weight_set);
  const auto start = std::chrono::steady_clock::now();
  for (size_t k = 0; k < keyframes.size(); ++k) {
    absl::StatusOr<PreparedKeyframe> prepared = PrepareKeyframe(Input(keyframes[k], k), options);
    if (!prepared.ok()) {
      std::fprintf(stderr, "%s: keyframe %zu: %s\n", name, k, prepared.status().ToString().c_str());
      return run;
    }
    const auto keyframe_start = std::chrono::steady_clock::now();
    absl::StatusOr<ComputedEdit> computed = ComputeKeyframeEdit(state, *prepared, options, 0);
    if (!computed.ok()) {
      std::fprintf(stderr, "%s: keyframe %zu: %s\n", name, k, computed.status().ToString().c_str());
      return run;
    }
    state.Apply(computed->edit, TakeDescriptors(*computed, *prepared));
    if (computed->edit.loop_edge) {
      run.closure_ms.push_back(MsSince(keyframe_start));
      run.closures += 1 + static_cast<int>(computed->edit.additional_loops.size());
    } else if (!computed->edit.pose_updates.empty()) {
      run.resumed_ms.push_back(MsSince(keyframe_start));
    }
    if ((k + 1) % 1000 == 0) {
      std::fprintf(stderr, "server_backend_bench: %s: keyframe %zu of %zu, %d closures, %.1f s\n",
                   name, k + 1, keyframes.size(), run.closures, MsSince(start) / 1e3);
    }
  }
  run.total_s = MsSince(start) / 1e3;
  std::vector<Pose2> poses;
  for (const GraphNode& node : state.graph().nodes) poses.push_back(node.T_world_node);
  run.chi2 = Se2Chi2(prefix, poses);
  run.ok = true;
  return run;
}

// The file's first `n` nodes and the edges among them.
Se2Problem Prefix(const Se2Problem& file, size_t n) {
  Se2Problem prefix;
  prefix.poses.assign(file.poses.begin(), file.poses.begin() + static_cast<std::ptrdiff_t>(n));
  for (const Se2Edge& e : file.edges) {
    if (static_cast<size_t>(std::max(e.from.value(), e.to.value())) < n) prefix.edges.push_back(e);
  }
  return prefix;
}

// The graph's JSON object; null if its file does not read.
nlohmann::ordered_json RunGraph(const Graph& g, const std::filesystem::path& path, size_t limit,
                                const std::vector<std::string>& backends,
                                const IncrementalBackendOptions& incremental,
                                int loops_per_keyframe) {
  absl::StatusOr<Se2GraphFile> file = ReadSe2GraphFile(path.string());
  if (!file.ok()) {
    std::fprintf(stderr, "%s: %s\n", g.name, file.status().ToString().c_str());
    return nullptr;
  }
  absl::StatusOr<std::vector<GraphFileKeyframe>> keyframes = GraphFileKeyframes(*file);
  if (!keyframes.ok()) return nullptr;
  if (limit > 0 && limit < keyframes->size()) keyframes->resize(limit);
  const Se2Problem prefix = Prefix(file->problem, keyframes->size());
  // As `loopmap import` sets it: the file's most loops on one keyframe.
  if (loops_per_keyframe == 0) {
    loops_per_keyframe = 1;
    for (const GraphFileKeyframe& k : *keyframes) {
      loops_per_keyframe = std::max(loops_per_keyframe, static_cast<int>(k.loops.size()));
    }
  }
  absl::StatusOr<Se2OptimizerResult> optimum = OptimizeSe2(prefix, Se2OptimizerOptions{});
  nlohmann::ordered_json out = {
      {"graph", g.name},
      {"keyframes", keyframes->size()},
      {"file_loops", prefix.edges.size() - (keyframes->size() - 1)},
      {"loops_per_keyframe", loops_per_keyframe},
      {"file_optimum_chi2",
       optimum.ok() ? JsonNumber(optimum->summary.final_chi2) : nlohmann::ordered_json()}};
  nlohmann::ordered_json backend_json = nlohmann::ordered_json::array();
  std::vector<std::pair<std::string, Run>> runs;
  for (const std::string& name : backends) {
    const GraphBackend backend = name == "ceres"         ? GraphBackend::kBatch
                                 : name == "incremental" ? GraphBackend::kIncremental
                                                         : GraphBackend::kRelaxation;
    std::fprintf(stderr, "server_backend_bench: %s with %s\n", g.name, name.c_str());
    Run run = Stream((std::string(g.name) + "/" + name).c_str(), *keyframes, prefix, backend,
                     incremental, loops_per_keyframe);
    backend_json.push_back({{"backend", name},
                            {"ok", run.ok},
                            {"closures", run.closures},
                            {"closure_ms", PercentilesJson(run.closure_ms)},
                            {"resumed_keyframes", run.resumed_ms.size()},
                            {"resumed_ms", PercentilesJson(run.resumed_ms)},
                            {"total_s", JsonNumber(run.total_s)},
                            {"chi2_file_edges", JsonNumber(run.chi2)}});
    runs.emplace_back(name, std::move(run));
  }
  out["backends"] = std::move(backend_json);
  // The baseline is the first backend listed (ceres by default).
  for (size_t k = 1; k < runs.size(); ++k) {
    const Run& base = runs[0].second;
    const Run& other = runs[k].second;
    if (!base.ok || !other.ok) continue;
    // No closures (percentiles 0) make a speedup null (JsonNumber).
    out[runs[k].first + "_vs_" + runs[0].first] = {
        {"closure_p50_speedup",
         JsonNumber(Percentile(base.closure_ms, 0.5) / Percentile(other.closure_ms, 0.5))},
        {"closure_p99_speedup",
         JsonNumber(Percentile(base.closure_ms, 0.99) / Percentile(other.closure_ms, 0.99))},
        {"total_speedup", JsonNumber(base.total_s / other.total_s)},
        {"chi2_ratio", JsonNumber(other.chi2 / base.chi2)}};
  }
  return out;
}

}  // namespace
}  // namespace loopmap

int main(int argc, char** argv) {
  using loopmap::kGraphs;
  std::vector<std::string> graphs = {"intel", "M3500"};
  std::vector<std::string> backends = {"ceres", "incremental"};
  size_t limit = 0;
  loopmap::IncrementalBackendOptions incremental;
  int loops_per_keyframe = 0;  // The file's most, as `loopmap import`.
  CLI::App app(
      "The server's write path per keyframe (prepare, compute, apply) fed a standard pose graph "
      "as `loopmap import` does, per backend",
      "server_backend_bench");
  std::vector<std::string> names;
  for (const loopmap::Graph& g : kGraphs) names.push_back(g.name);
  std::string graph;
  CLI::Option* graph_option =
      app.add_option("--graph", graph, "only this graph (default intel and M3500)")
          ->check(CLI::IsMember(names));
  app.add_option("--limit", limit, "keyframes streamed per graph (0 = all)")
      ->check(loopmap::AtLeast(0))
      ->capture_default_str();
  app.add_option("--backends", backends, "backends, comma-separated")
      ->delimiter(',')
      ->check(CLI::IsMember({"ceres", "incremental", "relaxation"}))
      ->capture_default_str();
  app.add_option("--loops-per-keyframe", loops_per_keyframe,
                 "proposed loops a keyframe may close (0 = the file's most)")
      ->check(loopmap::AtLeast(0))
      ->capture_default_str();
  app.add_option("--settle", incremental.max_settle_updates,
                 "IncrementalBackendOptions::max_settle_updates")
      ->capture_default_str();
  app.add_option("--settle-variables", incremental.max_settle_variables,
                 "IncrementalBackendOptions::max_settle_variables")
      ->capture_default_str();
  double relinearize = incremental.smoother.relinearize_translation;
  CLI::Option* relinearize_option =
      app.add_option("--relinearize", relinearize,
                     "the smoother's relinearisation thresholds, translation and rotation")
          ->capture_default_str();
  app.add_option("--top-budget", incremental.smoother.relinearize_top_budget,
                 "IncrementalSmootherOptions::relinearize_top_budget")
      ->capture_default_str();
  loopmap::AddChoice(app, "--resume", incremental.resume_settling, {{"0", false}, {"1", true}},
                     "IncrementalBackendOptions::resume_settling");
  if (std::optional<int> exit_code = loopmap::ParseBenchFlags(app, argc, argv)) {
    return *exit_code;
  }
  if (graph_option->count() > 0) graphs = {graph};
  if (relinearize_option->count() > 0) {
    incremental.smoother.relinearize_translation = relinearize;
    incremental.smoother.relinearize_rotation = relinearize;
  }
  // Every graph's file before any run, so that a missing one fails alone.
  std::vector<std::pair<const loopmap::Graph*, std::filesystem::path>> runs;
  for (const std::string& name : graphs) {
    for (const loopmap::Graph& g : kGraphs) {
      if (name != g.name) continue;
      absl::StatusOr<std::filesystem::path> path = loopmap::testing::RealDataPath(g.path);
      if (!path.ok()) {
        std::fprintf(stderr, "server_backend_bench: %s\n", path.status().ToString().c_str());
        return 1;
      }
      runs.emplace_back(&g, *std::move(path));
    }
  }
  nlohmann::ordered_json results = nlohmann::ordered_json::array();
  for (const auto& [g, path] : runs) {
    results.push_back(
        loopmap::RunGraph(*g, path, limit, backends, incremental, loops_per_keyframe));
  }
  const nlohmann::ordered_json out = {{"benchmark", "server_backend"}, {"graphs", results}};
  std::printf("%s\n", loopmap::DumpJson(out).c_str());
  return runs.empty() ? 2 : 0;
}
