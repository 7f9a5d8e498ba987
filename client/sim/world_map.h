// RenderWorldMap: a top-down picture of a World and trajectories through it,
// for eyeballing simulator output and for the CLI's reports.
//
// Walls are drawn in their texture's mean colour (so aliased walls visibly
// share a colour), trajectories as polylines with a dot at the start. +x is
// right and +y is up in the image.
//
// Thread-safety: a pure function; call it concurrently.
#ifndef LOOPMAP_CLIENT_SIM_WORLD_MAP_H_
#define LOOPMAP_CLIENT_SIM_WORLD_MAP_H_

#include <vector>

#include "client/sim/world.h"
#include "core/types.h"
#include "opencv2/core.hpp"

namespace loopmap::sim {

struct MapTrajectory {
  std::vector<Pose2> poses;  // T_world_robot, in order.
  cv::Scalar colour_bgr{0, 0, 255};
};

struct WorldMapOptions {
  double pixels_per_metre = 40.0;  // Clamped to [1, 400].
  double margin_m = 1.0;           // Around the walls' bounds.
  int wall_thickness_px = 4;
  int trajectory_thickness_px = 2;
};

// 8-bit BGR image on a white background.
cv::Mat RenderWorldMap(const World& world, const std::vector<MapTrajectory>& trajectories = {},
                       const WorldMapOptions& options = {});

}  // namespace loopmap::sim

#endif  // LOOPMAP_CLIENT_SIM_WORLD_MAP_H_
