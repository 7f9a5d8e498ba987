// Geometry conventions for all of loopmap, stated once.
//
// A Pose2 `T_a_b` is the pose of frame b expressed in frame a: a point p_b in
// b's frame is p_a = R(theta) * p_b + t. The world frame is the map's frame: the
// first node sits at the origin with heading 0. Angles are radians, counter-
// clockwise, wrapped to (-pi, pi]. Distances are metres.
//
// Composition reads left to right: T_a_c = Compose(T_a_b, T_b_c).
#ifndef LOOPMAP_CORE_TYPES_H_
#define LOOPMAP_CORE_TYPES_H_

#include <cmath>
#include <numbers>

namespace loopmap {

// Wraps an angle to (-pi, pi].
inline double WrapAngle(double a) {
  a = std::remainder(a, 2.0 * std::numbers::pi);
  if (a <= -std::numbers::pi) a += 2.0 * std::numbers::pi;
  return a;
}

struct Pose2 {
  double x = 0.0;
  double y = 0.0;
  double theta = 0.0;

  friend bool operator==(const Pose2&, const Pose2&) = default;
};

inline Pose2 Compose(const Pose2& T_a_b, const Pose2& T_b_c) {
  const double c = std::cos(T_a_b.theta), s = std::sin(T_a_b.theta);
  return {T_a_b.x + c * T_b_c.x - s * T_b_c.y, T_a_b.y + s * T_b_c.x + c * T_b_c.y,
          WrapAngle(T_a_b.theta + T_b_c.theta)};
}

inline Pose2 Inverse(const Pose2& T_a_b) {
  const double c = std::cos(T_a_b.theta), s = std::sin(T_a_b.theta);
  return {-c * T_a_b.x - s * T_a_b.y, s * T_a_b.x - c * T_a_b.y, WrapAngle(-T_a_b.theta)};
}

// T_a_b from two poses in a common frame w: Inverse(T_w_a) * T_w_b.
inline Pose2 Between(const Pose2& T_w_a, const Pose2& T_w_b) {
  return Compose(Inverse(T_w_a), T_w_b);
}

inline double Distance(const Pose2& a, const Pose2& b) { return std::hypot(a.x - b.x, a.y - b.y); }

}  // namespace loopmap

#endif  // LOOPMAP_CORE_TYPES_H_
