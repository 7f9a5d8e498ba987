// Panoramic image geometry shared by the simulator's renderer and the
// verifiers, stated once.
//
// A panorama W columns wide covers the full circle around the robot. Column u
// (its centre at u + 0.5) sees the bearing, relative to the robot's heading and
// counter-clockwise positive,
//     bearing(u) = pi - 2*pi*(u + 0.5) / W
// so the left edge looks backwards, the centre column looks straight ahead and
// columns to the right look to the robot's right. When the robot turns left by
// d_theta, every landmark moves right by d_theta * W / (2*pi) columns, so
//     theta_query - theta_candidate = (u_query - u_candidate) * 2*pi / W   (circular).
#ifndef LOOPMAP_CORE_PANORAMA_H_
#define LOOPMAP_CORE_PANORAMA_H_

#include <cmath>
#include <numbers>

#include "core/types.h"

namespace loopmap {

inline double PanoramaBearing(double u, int width) {
  return WrapAngle(std::numbers::pi - 2.0 * std::numbers::pi * (u + 0.5) / width);
}

// Heading change implied by a circular column shift du = u_query - u_candidate.
inline double PanoramaHeadingFromShift(double du, int width) {
  return WrapAngle(du * 2.0 * std::numbers::pi / width);
}

}  // namespace loopmap

#endif  // LOOPMAP_CORE_PANORAMA_H_
