// Commands that produce files: map render and simulate.
#include <cstdio>
#include <memory>
#include <string>

#include "absl/strings/str_format.h"
#include "base/status_macros.h"
#include "client/keyframe_log.h"
#include "client/sim/simulator.h"
#include "tools/commands.h"
#include "tools/map_render.h"
#include "tools/trajectory_error.h"

namespace loopmap {

namespace {

struct MapRenderFlags {
  std::string map;
  std::string out;
  int64_t version = 0;
  std::string gt;  // A keyframe-log directory; empty: none.
};

absl::Status RunMapRender(MapClient& client, const MapRenderFlags& flags) {
  const std::string& map = flags.map;
  const std::string& out = flags.out;
  LM_ASSIGN_OR_RETURN(FullGraph graph, client.GetGraph(map, flags.version));
  LM_ASSIGN_OR_RETURN(std::vector<v1::Closure> closures, client.ListClosures(map));
  MapRenderOptions options;
  options.title = absl::StrFormat("map \"%s\"", map);
  if (!flags.gt.empty()) {
    LM_ASSIGN_OR_RETURN(std::vector<KeyframeLogRow> rows, ReadKeyframeLog(flags.gt));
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

struct SimulateFlags {
  std::string out;
  sim::SimOptions options;
};

absl::Status RunSimulate(const SimulateFlags& flags) {
  const std::string& out = flags.out;
  const sim::SimOptions& options = flags.options;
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
      static_cast<unsigned long long>(options.seed), summary.distance_m, summary.final_odom_error_m,
      100 * summary.final_drift_fraction);
  return absl::OkStatus();
}

}  // namespace

void AddMapRenderCommand(CLI::App& map, ChosenCommand& chosen) {
  auto flags = std::make_shared<MapRenderFlags>();
  CLI::App* command = map.add_subcommand("render", "draw a map version as a PNG");
  AddMapFlag(*command, flags->map);
  command->add_option("--out", flags->out, "PNG file to write")->required();
  command->add_option("--version", flags->version, "map version; 0 = the head")
      ->check(AtLeast(0))
      ->capture_default_str();
  command->add_option("--gt", flags->gt,
                      "keyframe-log directory whose ground truth to draw and measure against");
  RunsOnline(*command, chosen, flags, &RunMapRender);
}

void AddSimulateCommand(CLI::App& parent, ChosenCommand& chosen) {
  auto flags = std::make_shared<SimulateFlags>();
  CLI::App* command = parent.add_subcommand(
      "simulate", "write a simulated robot's keyframe log to a directory (no server needed)");
  command->add_option("--out", flags->out, "directory to write the keyframe log to")->required();
  command
      ->add_option("--world", flags->options.world,
                   "simulator world: loop, aliased or aliased-near")
      ->capture_default_str();
  command->add_option("--seed", flags->options.seed, "odometry noise seed")
      ->check(AtLeast(0))
      ->capture_default_str();
  RunsOffline(*command, chosen, flags, &RunSimulate);
}

}  // namespace loopmap
