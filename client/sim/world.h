// World: the simulator's 2-D floor plan -- vertical wall segments of one
// height, each painted with a procedural WallTexture chosen by texture id --
// plus the route the simulated robot drives through it.
//
// Frames: wall and route coordinates are in the world frame (core/types.h).
// Every named world puts the route's start at the origin with heading 0, so
// the simulator's odometry frame and the world frame coincide at the start.
//
// Texture ids map to seeds deterministically (the same id looks the same in
// every world and run); two walls with one id look identical, which is how
// "aliased" builds perceptual aliasing.
//
// Thread-safety: build a World on one thread; once built it is immutable and
// all const methods are safe to call concurrently. Copies share textures.
#ifndef LOOPMAP_CLIENT_SIM_WORLD_H_
#define LOOPMAP_CLIENT_SIM_WORLD_H_

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "client/sim/wall_texture.h"

namespace loopmap::sim {

struct Point2 {
  double x = 0.0;
  double y = 0.0;
  friend bool operator==(const Point2&, const Point2&) = default;
};

// A wall from a to b. Texture coordinate s runs from 0 at a to |b - a| at b,
// whichever side the wall is seen from.
struct Wall {
  Point2 a;
  Point2 b;
  int texture_id = 0;
};

struct RayHit {
  int wall_index = -1;
  double distance_m = 0.0;  // Along the ray, in the floor plane.
  double s_m = 0.0;         // Texture coordinate along the wall.
  // |cos| of the angle between the ray and the wall normal: 1 head-on, ->0 at
  // grazing incidence (where one pixel spans a long stretch of wall).
  double cos_incidence = 1.0;
};

class World {
 public:
  explicit World(std::string name, double wall_height_m = 2.5);

  // Adds a wall; INVALID_ARGUMENT if it is shorter than 1 cm or not finite.
  absl::Status AddWall(Point2 a, Point2 b, int texture_id);
  // The route as waypoints; the simulator rounds its corners with
  // `corner_radius_m`. Validated when the simulator builds its Route.
  void SetRoute(std::vector<Point2> waypoints, double corner_radius_m);

  // Nearest wall hit by the ray from `origin` at world angle `angle_rad`
  // within max_range_m, or nullopt. Hits closer than 1 mm are ignored so a
  // ray leaving a wall does not hit it again.
  std::optional<RayHit> Raycast(Point2 origin, double angle_rad, double max_range_m) const;

  const std::string& name() const { return name_; }
  double wall_height_m() const { return wall_height_m_; }
  const std::vector<Wall>& walls() const { return walls_; }
  const WallTexture& texture(int texture_id) const { return *textures_.at(texture_id); }
  const std::vector<Point2>& route_waypoints() const { return route_waypoints_; }
  double route_corner_radius_m() const { return route_corner_radius_m_; }
  // Axis-aligned bounds of all walls: {min, max}.
  std::pair<Point2, Point2> Bounds() const;

  // How far apart in truth the two nodes of a closure must be for the
  // closure to count as false when a run is judged: 2 m unless the world's
  // aliasing is closer than that (a world with twins 1.6 m apart says so).
  double false_closure_m() const { return false_closure_m_; }
  void set_false_closure_m(double m) { false_closure_m_ = m; }

 private:
  std::string name_;
  double wall_height_m_;
  std::vector<Wall> walls_;
  std::map<int, std::shared_ptr<const WallTexture>> textures_;
  std::vector<Point2> route_waypoints_;
  double route_corner_radius_m_ = 0.0;
  double false_closure_m_ = 2.0;
};

// The named worlds (defined in named_worlds.cc):
//   "loop"    (default) 16 x 12 m: an outer corridor ring around two blocks
//             with a middle corridor, corridors 3 m wide. Route (~87 m): the
//             outer ring counter-clockwise, then up the middle corridor,
//             clockwise round the right block, west along the bottom through
//             the start and up the left side: every corridor is revisited
//             (some in the opposite direction) and the junctions are crossed.
//   "aliased" 21 x 12 m: two identical 9 m modules side by side (the same
//             wall textures at x and x + 9). Route (~78 m): the outer ring,
//             then the first module's bottom, the middle corridor and the
//             second module's top.
//   "aliased-near" 15 x 3.1 m: two parallel corridors 1.5 m wide either side
//             of a thin wall, painted alike (the same textures every 3 m
//             along both), so each place has twins 1.6 m across and 3 m
//             along; false closures are those joining nodes > 1.2 m apart.
//             Route: along A, round the east end, back along B, round the
//             west end.
// All routes start at the origin facing +x.
// NOT_FOUND for any other name.
absl::StatusOr<World> MakeWorld(std::string_view name);
std::vector<std::string> WorldNames();

}  // namespace loopmap::sim

#endif  // LOOPMAP_CLIENT_SIM_WORLD_H_
