// FreeFrontierHeadings: the directions a simulated robot could drive next,
// read from the world at its TRUE pose (a real robot would read them from its
// depth sensor, which sees the true world).
//
// Rule: `count` headings evenly spaced around the robot, relative to its
// heading (0, 2*pi/count, ...; wrapped to (-pi, pi]). A heading is free when
// three parallel rays -- along it from the robot's centre and from points
// robot_radius_m to either side -- all travel clear_m + robot_radius_m
// without meeting a wall: the robot's whole width can drive clear_m and still
// keep robot_radius_m between its front and the nearest wall. With the
// defaults (16 headings, 1.5 m, 0.3 m) a 1 m move along a free heading never
// comes closer than 0.8 m to a wall ahead.
//
// Thread-safety: pure functions of their arguments.
#ifndef LOOPMAP_CLIENT_SIM_FRONTIER_HEADINGS_H_
#define LOOPMAP_CLIENT_SIM_FRONTIER_HEADINGS_H_

#include <vector>

#include "absl/status/status.h"
#include "client/sim/world.h"
#include "core/types.h"

namespace loopmap::sim {

struct FrontierOptions {
  // Directions probed around the full circle. More gives finer steering and
  // costs 3 rays each.
  int count = 16;
  // Free distance required ahead, beyond the margin. Must exceed the move
  // length so a move never ends against a wall.
  double clear_m = 1.5;
  // Half the robot's width, and the margin kept ahead of it.
  double robot_radius_m = 0.3;

  absl::Status Validate() const;
};

// The free headings, relative to T_world_robot.theta (robot frame, radians,
// in increasing k order). Empty when the robot is boxed in. Requires
// options.Validate().ok().
std::vector<double> FreeFrontierHeadings(const World& world, const Pose2& T_world_robot,
                                         const FrontierOptions& options = {});

// True when the robot's swept width is clear for `distance_m` along the world
// angle `angle_rad` from `origin` (the per-heading test above).
bool CorridorClear(const World& world, Point2 origin, double angle_rad, double distance_m,
                   double half_width_m);

}  // namespace loopmap::sim

#endif  // LOOPMAP_CLIENT_SIM_FRONTIER_HEADINGS_H_
