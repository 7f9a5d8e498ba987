// The keyframe simulator: drives a robot along a named World's route and
// records what it would log -- corrupted odometry, panoramas, depth, and the
// ground truth the robot would not know.
//
// Frames: T_world_robot is ground truth in the world frame; T_odom_robot is
// raw odometry, integrated from (0, 0, 0) at the first keyframe. Every named
// world starts its route at the world origin with heading 0, so the odometry
// frame and the world frame coincide at the start and
// |T_odom_robot - T_world_robot| is the accumulated odometry error.
//
// Keyframes are taken every keyframe_spacing_m of TRUE distance (the first at
// distance 0); odometry is integrated over steps of at most step_m between
// them. Everything is deterministic in (options): the same options always
// write byte-identical logs.
//
// Thread-safety: the functions are reentrant; distinct calls share nothing.
#ifndef LOOPMAP_CLIENT_SIM_SIMULATOR_H_
#define LOOPMAP_CLIENT_SIM_SIMULATOR_H_

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "client/sim/renderer.h"
#include "client/sim/world.h"
#include "core/types.h"

namespace loopmap::sim {

struct SimOptions {
  std::string world = "loop";  // See MakeWorld().
  uint64_t seed = 1;           // Odometry noise seed (textures depend only on the world).
  // True distance between keyframes. Smaller gives denser logs and more
  // overlap between consecutive panoramas.
  double keyframe_spacing_m = 1.0;
  // Target final odometry position error as a fraction of distance driven
  // (calibrated on "loop"; individual seeds scatter around it). 0 = perfect.
  double drift_fraction = 0.055;
  // Stop after this much true distance; 0 drives the whole route. For short
  // test runs.
  double max_distance_m = 0.0;
  double speed_mps = 0.5;  // Sets the stamps: stamp = start_stamp_s + distance / speed.
  double start_stamp_s = 0.0;
  double step_m = 0.05;      // Odometry integration step; the noise is step-size invariant.
  bool write_scans = false;  // Also write a 2-D laser scan per keyframe (from the depth).
  RenderOptions render;

  absl::Status Validate() const;
};

struct SimKeyframe {
  int64_t seq = 0;
  double stamp = 0.0;
  double distance_m = 0.0;  // True distance driven so far.
  Pose2 T_world_robot;      // Ground truth.
  Pose2 T_odom_robot;       // Corrupted odometry.
};

// An outcome, not an error: how the run went.
struct SimSummary {
  int keyframes = 0;
  double distance_m = 0.0;
  double final_odom_error_m = 0.0;    // |t_odom - t_world| at the last keyframe.
  double final_drift_fraction = 0.0;  // final_odom_error_m / distance_m.
  double max_odom_error_m = 0.0;
  double final_heading_error_rad = 0.0;
};

// The keyframe poses only, no rendering (cheap; for tests and planning).
absl::StatusOr<std::vector<SimKeyframe>> SimulateTrajectory(const SimOptions& options,
                                                            const World& world);

SimSummary Summarize(const std::vector<SimKeyframe>& keyframes);

// Called after each keyframe is written, with (done, total).
using ProgressFn = std::function<void(int done, int total)>;

// Writes a complete keyframe log to out_dir (created if needed; existing
// files of the same names are overwritten): images/NNNNNN.png (the panorama),
// depth/NNNNNN.txt, scan/NNNNNN.txt when write_scans, and keyframes.csv with
// ground truth, written last so a partial run leaves no readable log.
absl::StatusOr<SimSummary> SimulateToKeyframeLog(const SimOptions& options,
                                                 const std::filesystem::path& out_dir,
                                                 const ProgressFn& progress = nullptr);

}  // namespace loopmap::sim

#endif  // LOOPMAP_CLIENT_SIM_SIMULATOR_H_
