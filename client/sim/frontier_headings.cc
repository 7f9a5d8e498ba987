#include "client/sim/frontier_headings.h"

#include <cmath>
#include <numbers>

#include "absl/strings/str_cat.h"

namespace loopmap::sim {

absl::Status FrontierOptions::Validate() const {
  if (count < 1 || count > 360) {
    return absl::InvalidArgumentError(
        absl::StrCat("FrontierOptions.count ", count, " must be in [1, 360]"));
  }
  if (!(clear_m > 0.0 && clear_m < 100.0) || !(robot_radius_m >= 0.0 && robot_radius_m < 10.0)) {
    return absl::InvalidArgumentError(absl::StrCat("FrontierOptions.clear_m ", clear_m,
                                                   " must be in (0, 100) and robot_radius_m ",
                                                   robot_radius_m, " in [0, 10)"));
  }
  return absl::OkStatus();
}

bool CorridorClear(const World& world, Point2 origin, double angle_rad, double distance_m,
                   double half_width_m) {
  // Unit normal to the left of the direction of travel.
  const double nx = -std::sin(angle_rad), ny = std::cos(angle_rad);
  for (double side : {0.0, -1.0, 1.0}) {
    if (side != 0.0 && half_width_m <= 0.0) break;
    const Point2 start{origin.x + side * half_width_m * nx, origin.y + side * half_width_m * ny};
    if (world.Raycast(start, angle_rad, distance_m).has_value()) return false;
  }
  return true;
}

std::vector<double> FreeFrontierHeadings(const World& world, const Pose2& T_world_robot,
                                         const FrontierOptions& options) {
  std::vector<double> free;
  const Point2 origin{T_world_robot.x, T_world_robot.y};
  for (int k = 0; k < options.count; ++k) {
    const double relative = WrapAngle(2.0 * std::numbers::pi * k / options.count);
    if (CorridorClear(world, origin, T_world_robot.theta + relative,
                      options.clear_m + options.robot_radius_m, options.robot_radius_m)) {
      free.push_back(relative);
    }
  }
  return free;
}

}  // namespace loopmap::sim
