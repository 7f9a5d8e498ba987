// Commands that produce files: map render and simulate.
#include <cstdio>

#include "absl/strings/str_format.h"
#include "base/status_macros.h"
#include "client/keyframe_log.h"
#include "client/sim/simulator.h"
#include "tools/commands.h"
#include "tools/map_render.h"
#include "tools/trajectory_error.h"

namespace loopmap {

absl::Status RunMapRender(MapClient& client, const CliArgs& args) {
  LM_ASSIGN_OR_RETURN(std::string map, args.required("map"));
  LM_ASSIGN_OR_RETURN(std::string out, args.required("out"));
  LM_ASSIGN_OR_RETURN(int64_t version, args.integer("version", 0));
  LM_ASSIGN_OR_RETURN(FullGraph graph, client.GetGraph(map, version));
  LM_ASSIGN_OR_RETURN(std::vector<v1::Closure> closures, client.ListClosures(map));
  MapRenderOptions options;
  options.title = absl::StrFormat("map \"%s\"", map);
  if (std::optional<std::string> gt = args.get("gt")) {
    LM_ASSIGN_OR_RETURN(std::vector<KeyframeLogRow> rows, ReadKeyframeLog(*gt));
    options.ground_truth = GroundTruthByNode(rows, graph);
    const TrajectoryError error = ComputeTrajectoryError(rows, graph);
    std::printf("trajectory error over %d nodes: odometry RMSE %.3f m, map RMSE %.3f m\n",
                error.compared, error.odometry_rmse_m, error.map_rmse_m);
  }
  LM_RETURN_IF_ERROR(RenderMapPng(graph, closures, options, out));
  std::printf("wrote %s (%zu nodes, %zu closures)\n", out.c_str(), graph.nodes.size(),
              closures.size());
  return absl::OkStatus();
}

absl::Status RunSimulate(const CliArgs& args) {
  LM_ASSIGN_OR_RETURN(std::string out, args.required("out"));
  sim::SimOptions options;
  options.world = args.get("world").value_or(options.world);
  LM_ASSIGN_OR_RETURN(int64_t seed, args.integer("seed", 1));
  options.seed = static_cast<uint64_t>(seed);
  int last_percent = -1;
  LM_ASSIGN_OR_RETURN(sim::SimSummary summary,
                      sim::SimulateToKeyframeLog(options, out, [&](int done, int total) {
                        const int percent = total > 0 ? 100 * done / total : 100;
                        if (percent / 10 != last_percent / 10) {
                          std::fprintf(stderr, "  simulating: %d/%d keyframes\n", done, total);
                          last_percent = percent;
                        }
                      }));
  std::printf(
      "wrote %d keyframes to %s: world \"%s\", seed %llu, %.1f m driven, final odometry error "
      "%.2f m (%.1f %% of distance)\n",
      summary.keyframes, out.c_str(), options.world.c_str(),
      static_cast<unsigned long long>(options.seed), summary.distance_m,
      summary.final_odom_error_m, 100 * summary.final_drift_fraction);
  return absl::OkStatus();
}

}  // namespace loopmap
