// Test-only: ray-cast 2-D laser scans of line-segment worlds (an irregular
// room with pillars, a long corridor), for Scan Context and ICP tests.
// Header-only; pure.
#ifndef LOOPMAP_CORE_APPEARANCE_LASER_TESTING_SYNTHETIC_SCANS_H_
#define LOOPMAP_CORE_APPEARANCE_LASER_TESTING_SYNTHETIC_SCANS_H_

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <vector>

#include "core/types.h"

namespace loopmap::testing {

struct Segment {
  double x0, y0, x1, y1;
};

struct SyntheticScan {
  double angle_min = 0.0;
  double angle_increment = 0.0;
  std::vector<float> ranges;
};

// An L-shaped room (about 12 x 9 m) with three rectangular pillars and a
// notch; nothing in it is symmetric, so a scan fixes the pose.
inline std::vector<Segment> IrregularRoom() {
  std::vector<Segment> w;
  auto poly = [&w](std::vector<std::pair<double, double>> p) {
    for (size_t i = 0; i < p.size(); ++i) {
      const auto& a = p[i];
      const auto& b = p[(i + 1) % p.size()];
      w.push_back({a.first, a.second, b.first, b.second});
    }
  };
  poly({{-4, -3}, {8, -3}, {8, 2}, {5, 2}, {5, 6}, {1.5, 6}, {1.5, 5}, {-1, 5}, {-1, 6}, {-4, 6}});
  poly({{2, -1}, {2.6, -1}, {2.6, -0.4}, {2, -0.4}});
  poly({{-2.5, 2}, {-1.7, 2}, {-1.7, 3.2}, {-2.5, 3.2}});
  poly({{6, -2}, {6.3, -2}, {6.3, 0.5}, {6, 0.5}});
  return w;
}

// Two parallel walls 2 m apart along x, 200 m long: beyond a 20 m range the
// scan looks the same after any shift along x.
inline std::vector<Segment> LongCorridor() { return {{-100, -1, 100, -1}, {-100, 1, 100, 1}}; }

// A 180-degree, 1-degree scan (180 beams from -90 degrees) from
// T_world_sensor, ranges beyond max_range are 0; optional Gaussian range
// noise with the given sigma and seed.
inline SyntheticScan RayCast(const std::vector<Segment>& world, const Pose2& T_world_sensor,
                             double max_range = 30.0, double sigma = 0.0, uint32_t seed = 1,
                             int beams = 180, double fov = std::numbers::pi) {
  SyntheticScan scan;
  scan.angle_min = -fov / 2;
  scan.angle_increment = fov / beams;
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma > 0 ? sigma : 1.0);
  for (int i = 0; i < beams; ++i) {
    const double a = T_world_sensor.theta + scan.angle_min + i * scan.angle_increment;
    const double dx = std::cos(a), dy = std::sin(a);
    double best = std::numeric_limits<double>::infinity();
    for (const Segment& s : world) {
      const double ex = s.x1 - s.x0, ey = s.y1 - s.y0;
      const double den = dx * ey - dy * ex;
      if (std::abs(den) < 1e-12) continue;
      const double wx = s.x0 - T_world_sensor.x, wy = s.y0 - T_world_sensor.y;
      const double t = (wx * ey - wy * ex) / den;
      const double u = (wx * dy - wy * dx) / den;
      if (t > 1e-9 && u >= 0.0 && u <= 1.0) best = std::min(best, t);
    }
    double r = best;
    if (sigma > 0 && std::isfinite(r)) r += noise(rng);
    scan.ranges.push_back(std::isfinite(r) && r < max_range ? static_cast<float>(r) : 0.f);
  }
  return scan;
}

}  // namespace loopmap::testing

#endif  // LOOPMAP_CORE_APPEARANCE_LASER_TESTING_SYNTHETIC_SCANS_H_
