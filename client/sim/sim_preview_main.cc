// loopmap_sim_preview [out_dir] [world] [seed]: writes, for eyeballing,
//   out_dir/world_map.png     walls + ground truth (green) + odometry (red),
//   out_dir/panorama_NNN.png  panoramas every 10 keyframes (scaled up 3x),
//   out_dir/log/              the full keyframe log (SimulateToKeyframeLog),
// and prints the run's summary, the mean render time per panorama and the
// time to write the log as JSON.
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>

#include "absl/strings/str_format.h"
#include "base/json_number.h"
#include "client/sim/renderer.h"
#include "client/sim/simulator.h"
#include "client/sim/world.h"
#include "client/sim/world_map.h"
#include "opencv2/imgcodecs.hpp"
#include "opencv2/imgproc.hpp"
#include "tools/flags.h"

namespace loopmap::sim {
namespace {

int Run(const std::filesystem::path& out_dir, const SimOptions& options) {
  absl::StatusOr<World> world = MakeWorld(options.world);
  if (!world.ok()) return std::fprintf(stderr, "%s\n", world.status().ToString().c_str()), 1;
  absl::StatusOr<std::vector<SimKeyframe>> keyframes = SimulateTrajectory(options, *world);
  if (!keyframes.ok()) {
    return std::fprintf(stderr, "%s\n", keyframes.status().ToString().c_str()), 1;
  }
  std::filesystem::create_directories(out_dir);
  MapTrajectory truth{{}, cv::Scalar(0, 160, 0)}, odom{{}, cv::Scalar(0, 0, 220)};
  double render_seconds = 0.0;
  for (const SimKeyframe& k : *keyframes) {
    truth.poses.push_back(k.T_world_robot);
    odom.poses.push_back(k.T_odom_robot);
    const auto start = std::chrono::steady_clock::now();
    const Panorama panorama = RenderPanorama(*world, k.T_world_robot, options.render);
    render_seconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (k.seq % 10 == 0) {
      cv::Mat big;
      cv::resize(panorama.image, big, cv::Size(), 3, 3, cv::INTER_NEAREST);
      cv::imwrite((out_dir / absl::StrFormat("panorama_%03d.png", k.seq)).string(), big);
    }
  }
  cv::imwrite((out_dir / "world_map.png").string(), RenderWorldMap(*world, {truth, odom}));
  const auto log_start = std::chrono::steady_clock::now();
  absl::StatusOr<SimSummary> logged = SimulateToKeyframeLog(options, out_dir / "log");
  const double log_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - log_start).count();
  if (!logged.ok()) return std::fprintf(stderr, "%s\n", logged.status().ToString().c_str()), 1;
  const SimSummary s = Summarize(*keyframes);
  const nlohmann::ordered_json out = {
      {"world", options.world},
      {"seed", options.seed},
      {"keyframes", s.keyframes},
      {"distance_m", JsonNumber(s.distance_m)},
      {"final_odom_error_m", JsonNumber(s.final_odom_error_m)},
      {"final_drift_fraction", JsonNumber(s.final_drift_fraction)},
      {"max_odom_error_m", JsonNumber(s.max_odom_error_m)},
      {"final_heading_error_rad", JsonNumber(s.final_heading_error_rad)},
      {"render_ms_per_panorama", JsonNumber(1e3 * render_seconds / std::max(1, s.keyframes))},
      {"log_write_s", JsonNumber(log_seconds)}};
  std::printf("%s\n", DumpJson(out).c_str());
  return 0;
}

}  // namespace
}  // namespace loopmap::sim

int main(int argc, char** argv) {
  std::string out_dir = "/tmp/loopmap_sim_preview";
  loopmap::sim::SimOptions options;
  CLI::App app(
      "Writes a simulated run for eyeballing (world_map.png, panorama_NNN.png, log/) and prints "
      "its summary as JSON",
      "loopmap_sim_preview");
  app.add_option("OUT_DIR", out_dir, "directory to write to")->capture_default_str();
  app.add_option("WORLD", options.world, "simulator world: loop, aliased or aliased-near")
      ->capture_default_str();
  app.add_option("SEED", options.seed, "odometry noise seed")
      ->check(loopmap::AtLeast(0))
      ->capture_default_str();
  if (std::optional<int> exit_code = loopmap::ParseFlags(app, argc, argv)) return *exit_code;
  return loopmap::sim::Run(out_dir, options);
}
