#include "client/sim/simulator.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <system_error>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "base/status_macros.h"
#include "client/keyframe_log.h"
#include "client/sim/odometry_noise.h"
#include "client/sim/route.h"
#include "core/panorama.h"
#include "opencv2/imgcodecs.hpp"

namespace loopmap::sim {
namespace {

namespace fs = std::filesystem;

// The panorama's depth as a counter-clockwise laser scan: column W-1 has the
// most negative bearing (core/panorama.h), so the scan runs the columns
// backwards.
LaserScan ScanFromDepth(const std::vector<float>& depth) {
  const int w = static_cast<int>(depth.size());
  LaserScan scan;
  scan.angle_min = PanoramaBearing(w - 1, w);
  scan.angle_increment = 2.0 * std::numbers::pi / w;
  scan.ranges.assign(depth.rbegin(), depth.rend());
  return scan;
}

absl::Status WritePng(const fs::path& path, const cv::Mat& image) {
  try {
    if (!cv::imwrite(path.string(), image)) {
      return absl::UnavailableError(absl::StrCat(path.string(), ": cv::imwrite failed"));
    }
  } catch (const cv::Exception& e) {
    return absl::UnavailableError(absl::StrCat(path.string(), ": ", e.what()));
  }
  return absl::OkStatus();
}

absl::Status MakeDirectory(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return absl::UnavailableError(absl::StrCat("create ", dir.string(), ": ", ec.message()));
  return absl::OkStatus();
}

}  // namespace

absl::Status SimOptions::Validate() const {
  if (!(keyframe_spacing_m >= 0.05 && keyframe_spacing_m <= 100.0)) {
    return absl::InvalidArgumentError(absl::StrCat("SimOptions.keyframe_spacing_m ",
                                                   keyframe_spacing_m, " must be in [0.05, 100]"));
  }
  if (!(drift_fraction >= 0.0 && drift_fraction <= 0.5)) {
    return absl::InvalidArgumentError(
        absl::StrCat("SimOptions.drift_fraction ", drift_fraction, " must be in [0, 0.5]"));
  }
  if (!(max_distance_m >= 0.0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("SimOptions.max_distance_m ", max_distance_m, " must be >= 0"));
  }
  if (!(speed_mps > 0.0) || !std::isfinite(start_stamp_s)) {
    return absl::InvalidArgumentError(
        "SimOptions.speed_mps must be positive and start_stamp_s finite");
  }
  if (!(step_m > 0.0 && step_m <= keyframe_spacing_m)) {
    return absl::InvalidArgumentError(
        absl::StrCat("SimOptions.step_m ", step_m, " must be in (0, keyframe_spacing_m]"));
  }
  LM_RETURN_IF_ERROR(OdometryNoiseOptions::ForDriftFraction(drift_fraction).Validate());
  return render.Validate();
}

absl::StatusOr<std::vector<SimKeyframe>> SimulateTrajectory(const SimOptions& options,
                                                            const World& world) {
  LM_RETURN_IF_ERROR(options.Validate());
  LM_ASSIGN_OR_RETURN(Route route,
                      Route::FromWaypoints(world.route_waypoints(), world.route_corner_radius_m()));
  // The noise seed is mixed so seed 1 and seed 2 are unrelated streams.
  OdometryNoise noise(OdometryNoiseOptions::ForDriftFraction(options.drift_fraction),
                      MixSeed(options.seed));
  const Pose2 T_world_start = route.PoseAt(0.0);
  const double length = options.max_distance_m > 0.0
                            ? std::min(options.max_distance_m, route.length_m())
                            : route.length_m();
  const int count = static_cast<int>(std::floor(length / options.keyframe_spacing_m + 1e-9)) + 1;
  std::vector<SimKeyframe> keyframes;
  keyframes.reserve(count);
  Pose2 T_odom_robot;  // Odometry starts at the identity by definition.
  Pose2 T_world_prev = T_world_start;
  double s_prev = 0.0;
  for (int k = 0; k < count; ++k) {
    const double s_key = k * options.keyframe_spacing_m;
    // Integrate in equal sub-steps so each keyframe lands exactly at s_key.
    const int steps = std::max(1, static_cast<int>(std::ceil((s_key - s_prev) / options.step_m)));
    for (int i = 1; k > 0 && i <= steps; ++i) {
      const Pose2 T_world_cur = route.PoseAt(s_prev + (s_key - s_prev) * i / steps);
      T_odom_robot = Compose(T_odom_robot, noise.Corrupt(Between(T_world_prev, T_world_cur)));
      T_world_prev = T_world_cur;
    }
    s_prev = s_key;
    keyframes.push_back(SimKeyframe{k, options.start_stamp_s + s_key / options.speed_mps, s_key,
                                    T_world_prev, T_odom_robot});
  }
  return keyframes;
}

SimSummary Summarize(const std::vector<SimKeyframe>& keyframes) {
  SimSummary summary;
  summary.keyframes = static_cast<int>(keyframes.size());
  for (const SimKeyframe& k : keyframes) {
    summary.max_odom_error_m =
        std::max(summary.max_odom_error_m, Distance(k.T_odom_robot, k.T_world_robot));
  }
  if (keyframes.empty()) return summary;
  const SimKeyframe& last = keyframes.back();
  summary.distance_m = last.distance_m;
  summary.final_odom_error_m = Distance(last.T_odom_robot, last.T_world_robot);
  summary.final_drift_fraction =
      summary.distance_m > 0.0 ? summary.final_odom_error_m / summary.distance_m : 0.0;
  summary.final_heading_error_rad = WrapAngle(last.T_odom_robot.theta - last.T_world_robot.theta);
  return summary;
}

absl::StatusOr<SimSummary> SimulateToKeyframeLog(const SimOptions& options, const fs::path& out_dir,
                                                 const ProgressFn& progress) {
  LM_RETURN_IF_ERROR(options.Validate());
  LM_ASSIGN_OR_RETURN(World world, MakeWorld(options.world));
  LM_ASSIGN_OR_RETURN(std::vector<SimKeyframe> keyframes, SimulateTrajectory(options, world));
  // An old index would describe the images this run is about to overwrite.
  std::error_code ec;
  fs::remove(out_dir / kKeyframeLogFileName, ec);
  if (ec)
    return absl::UnavailableError(
        absl::StrCat("remove old log in ", out_dir.string(), ": ", ec.message()));
  LM_RETURN_IF_ERROR(MakeDirectory(out_dir / "images"));
  LM_RETURN_IF_ERROR(MakeDirectory(out_dir / "depth"));
  if (options.write_scans) LM_RETURN_IF_ERROR(MakeDirectory(out_dir / "scan"));

  std::vector<KeyframeLogRow> rows;
  rows.reserve(keyframes.size());
  for (size_t i = 0; i < keyframes.size(); ++i) {
    const SimKeyframe& k = keyframes[i];
    const std::string stem = absl::StrFormat("%06d", k.seq);
    KeyframeLogRow row;
    row.seq = k.seq;
    row.stamp = k.stamp;
    row.odom = k.T_odom_robot;
    row.ground_truth = k.T_world_robot;
    row.image_path = absl::StrCat("images/", stem, ".png");
    row.depth_path = absl::StrCat("depth/", stem, ".txt");
    const Panorama panorama = RenderPanorama(world, k.T_world_robot, options.render);
    LM_RETURN_IF_ERROR(WritePng(out_dir / row.image_path, panorama.image));
    LM_RETURN_IF_ERROR(WriteDepthFile(out_dir / row.depth_path, panorama.depth));
    if (options.write_scans) {
      row.scan_path = absl::StrCat("scan/", stem, ".txt");
      LM_RETURN_IF_ERROR(WriteScanFile(out_dir / row.scan_path, ScanFromDepth(panorama.depth)));
    }
    rows.push_back(std::move(row));
    if (progress) progress(static_cast<int>(i) + 1, static_cast<int>(keyframes.size()));
  }
  LM_RETURN_IF_ERROR(WriteKeyframeLog(out_dir, rows));
  return Summarize(keyframes);
}

}  // namespace loopmap::sim
