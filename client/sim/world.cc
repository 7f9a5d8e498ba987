#include "client/sim/world.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "absl/strings/str_cat.h"
#include "client/sim/sim_random.h"

namespace loopmap::sim {
namespace {

// Separates texture seeds from every other use of MixSeed.
constexpr uint64_t kTextureSeedSalt = 0x7465787475726531ULL;  // "texture1"

double Cross(double ax, double ay, double bx, double by) { return ax * by - ay * bx; }

}  // namespace

World::World(std::string name, double wall_height_m)
    : name_(std::move(name)), wall_height_m_(wall_height_m) {}

absl::Status World::AddWall(Point2 a, Point2 b, int texture_id) {
  const double length = std::hypot(b.x - a.x, b.y - a.y);
  if (!std::isfinite(length) || length < 0.01) {
    return absl::InvalidArgumentError(absl::StrCat("world \"", name_, "\": wall ", walls_.size(),
                                                   " (texture ", texture_id,
                                                   ") is shorter than 1 cm or not finite"));
  }
  walls_.push_back({a, b, texture_id});
  if (!textures_.contains(texture_id)) {
    WallTextureOptions options;
    options.height_m = wall_height_m_;
    textures_.emplace(texture_id,
                      std::make_shared<const WallTexture>(WallTexture::Generate(
                          MixSeed(static_cast<uint64_t>(texture_id) ^ kTextureSeedSalt), options)));
  }
  return absl::OkStatus();
}

void World::SetRoute(std::vector<Point2> waypoints, double corner_radius_m) {
  route_waypoints_ = std::move(waypoints);
  route_corner_radius_m_ = corner_radius_m;
}

std::optional<RayHit> World::Raycast(Point2 origin, double angle_rad, double max_range_m) const {
  const double dx = std::cos(angle_rad), dy = std::sin(angle_rad);
  std::optional<RayHit> best;
  double best_distance = max_range_m;
  for (size_t i = 0; i < walls_.size(); ++i) {
    const Wall& w = walls_[i];
    const double ex = w.b.x - w.a.x, ey = w.b.y - w.a.y;
    const double denom = Cross(dx, dy, ex, ey);
    if (std::abs(denom) < 1e-12) continue;  // Parallel: never a visible hit.
    const double ox = w.a.x - origin.x, oy = w.a.y - origin.y;
    const double r = Cross(ox, oy, ex, ey) / denom;
    const double t = Cross(ox, oy, dx, dy) / denom;
    if (r < 1e-3 || r >= best_distance || t < 0.0 || t > 1.0) continue;
    const double length = std::hypot(ex, ey);
    best_distance = r;
    best = RayHit{static_cast<int>(i), r, t * length, std::abs(denom) / length};
  }
  return best;
}

std::pair<Point2, Point2> World::Bounds() const {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  Point2 lo{kInf, kInf}, hi{-kInf, -kInf};
  for (const Wall& w : walls_) {
    for (const Point2& p : {w.a, w.b}) {
      lo = {std::min(lo.x, p.x), std::min(lo.y, p.y)};
      hi = {std::max(hi.x, p.x), std::max(hi.y, p.y)};
    }
  }
  return {lo, hi};
}

}  // namespace loopmap::sim
