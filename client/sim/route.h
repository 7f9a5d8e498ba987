// Route: the smooth path the simulated robot drives, built from waypoints by
// replacing each corner with a circular arc of a fixed radius (so heading is
// continuous and odometry sees realistic turns, not in-place spins).
//
// Guarantees: PoseAt(s) is continuous in s, with heading tangent to the path;
// PoseAt(0) is the first waypoint facing the second. Arc length s is the true
// distance travelled.
//
// Thread-safety: immutable value; safe to share.
#ifndef LOOPMAP_CLIENT_SIM_ROUTE_H_
#define LOOPMAP_CLIENT_SIM_ROUTE_H_

#include <vector>

#include "absl/status/statusor.h"
#include "client/sim/world.h"
#include "core/types.h"

namespace loopmap::sim {

class Route {
 public:
  // Drives `waypoints` `laps` times. INVALID_ARGUMENT when there are fewer
  // than two waypoints, consecutive waypoints coincide, a corner turns by more
  // than 170 degrees, an arc does not fit between its neighbours, or laps > 1
  // and the route does not end where it starts.
  static absl::StatusOr<Route> FromWaypoints(const std::vector<Point2>& waypoints,
                                             double corner_radius_m, int laps = 1);

  double length_m() const { return length_m_; }
  // T_world_robot after travelling s_m along the route; s is clamped to
  // [0, length_m()].
  Pose2 PoseAt(double s_m) const;

 private:
  // A line (curvature 0) or an arc, from its start pose.
  struct Piece {
    double s_start;
    Pose2 start;
    double length;
    double curvature;  // 1/m, positive turning left.
  };
  explicit Route(std::vector<Piece> pieces);

  std::vector<Piece> pieces_;
  double length_m_ = 0.0;
};

}  // namespace loopmap::sim

#endif  // LOOPMAP_CLIENT_SIM_ROUTE_H_
