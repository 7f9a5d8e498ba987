// RenderPanorama: what the simulated robot's 360-degree camera sees.
//
// Geometry follows core/panorama.h exactly: column u looks along the bearing
//     pi - 2*pi*(u + 0.5) / W   (relative to the robot heading, CCW positive)
// so turning the robot left by d_theta shifts the image right by
// d_theta * W / (2*pi) columns (circularly). Rows are equiangular in
// elevation, row 0 at the top: row v looks up by
//     vertical_fov/2 - vertical_fov * (v + 0.5) / H.
// Per column one ray finds the nearest wall (range d, wall coordinate s); a
// row at elevation e meets that wall at height camera_height + d * tan(e) and
// samples the wall texture there, area-averaged over the pixel's footprint.
// Above the wall is sky, below the floor, each one flat shade, so all the
// appearance is on the walls and a wall point looks the same from any pose.
//
// depth[u] is d in metres (the horizontal range along the ray), 0 when the
// ray hits nothing within max_range_m.
//
// Thread-safety: a pure function of its arguments; call it concurrently.
#ifndef LOOPMAP_CLIENT_SIM_RENDERER_H_
#define LOOPMAP_CLIENT_SIM_RENDERER_H_

#include <numbers>
#include <vector>

#include "absl/status/status.h"
#include "client/sim/world.h"
#include "core/types.h"
#include "opencv2/core.hpp"

namespace loopmap::sim {

struct RenderOptions {
  int width = 320;  // Columns over the full circle.
  int height = 64;  // Rows over vertical_fov_rad.
  // Total vertical field of view, centred on the horizon. 60 degrees shows a
  // 2.5 m wall 1.5 m away from its lower part to near its top.
  double vertical_fov_rad = 60.0 * std::numbers::pi / 180.0;
  double camera_height_m = 1.0;  // Below the wall height, or walls show no top.
  double max_range_m = 100.0;    // Rays beyond this see sky and floor.
  cv::Vec3b floor_bgr{70, 80, 90};
  cv::Vec3b sky_bgr{225, 215, 205};

  absl::Status Validate() const;
};

struct Panorama {
  cv::Mat image;             // CV_8UC3, BGR, height x width.
  std::vector<float> depth;  // Per column, metres; 0 = no return.
};

// T_world_robot is the robot's pose in the world frame; the camera sits on
// the robot's vertical axis. Requires options.Validate().ok() (aborts
// otherwise: a programmer error, validated once by SimOptions).
Panorama RenderPanorama(const World& world, const Pose2& T_world_robot,
                        const RenderOptions& options = {});

}  // namespace loopmap::sim

#endif  // LOOPMAP_CLIENT_SIM_RENDERER_H_
