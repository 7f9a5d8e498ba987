// Se2EdgeLinearizer: the error of one g2o EDGE_SE2 (se2_problem.h) and its
// exact Jacobians with respect to (x, y, theta) of both poses, written once in
// plain Eigen. The Ceres cost (se2_edge_cost.h) whitens it; the incremental
// smoother (incremental_smoother.h) builds its Hessian blocks from it.
//
// theta is a plain real: the error wraps the angle difference, so headings may
// leave (-pi, pi] without changing the error, and the Jacobian is that of the
// unwrapped coordinates (the derivative of the wrap is 1).
//
// Thread-safety: immutable after construction.
#ifndef LOOPMAP_CORE_GRAPH_OPTIMIZER_SE2_EDGE_LINEARIZER_H_
#define LOOPMAP_CORE_GRAPH_OPTIMIZER_SE2_EDGE_LINEARIZER_H_

#include <cmath>

#include "Eigen/Core"
#include "core/types.h"

namespace loopmap {

class Se2EdgeLinearizer {
 public:
  // `T_from_to` is the edge's measurement Z.
  explicit Se2EdgeLinearizer(const Pose2& T_from_to)
      : t_z_(T_from_to.x, T_from_to.y),
        theta_z_(T_from_to.theta),
        cz_(std::cos(T_from_to.theta)),
        sz_(std::sin(T_from_to.theta)) {}

  // e = t2v(Z^-1 * T_world_from^-1 * T_world_to) at p_from, p_to (each
  // (x, y, theta)), and de/dp_from, de/dp_to unless null.
  void Evaluate(const double* p_from, const double* p_to, Eigen::Vector3d* error,
                Eigen::Matrix3d* J_from, Eigen::Matrix3d* J_to) const {
    const double c = std::cos(p_from[2]), s = std::sin(p_from[2]);
    const double dx = p_to[0] - p_from[0], dy = p_to[1] - p_from[1];
    // p = R_from^T (t_to - t_from): where `to` sits in `from`'s frame.
    const double px = c * dx + s * dy, py = -s * dx + c * dy;
    const double qx = px - t_z_.x(), qy = py - t_z_.y();
    *error = Eigen::Vector3d(cz_ * qx + sz_ * qy, -sz_ * qx + cz_ * qy,
                             Wrap(p_to[2] - p_from[2] - theta_z_));
    // M = R_z^T R_from^T = R(theta_from + theta_z)^T.
    const double cm = cz_ * c - sz_ * s, sm = sz_ * c + cz_ * s;
    if (J_from != nullptr) {
      // d e_t / d theta_from = R_z^T [p_y; -p_x].
      *J_from << -cm, -sm, cz_ * py - sz_ * px,  //
          sm, -cm, -sz_ * py - cz_ * px,         //
          0.0, 0.0, -1.0;
    }
    if (J_to != nullptr) {
      *J_to << cm, sm, 0.0,  //
          -sm, cm, 0.0,      //
          0.0, 0.0, 1.0;
    }
  }

 private:
  // To [-pi, pi), by floor as WrapAngleT (se2_edge_cost.h) does for Jets, so
  // the Ceres cost built on this class keeps its residual bit for bit.
  static double Wrap(double a) { return a - 2.0 * M_PI * std::floor((a + M_PI) / (2.0 * M_PI)); }

  Eigen::Vector2d t_z_;
  double theta_z_;
  double cz_, sz_;
};

}  // namespace loopmap

#endif  // LOOPMAP_CORE_GRAPH_OPTIMIZER_SE2_EDGE_LINEARIZER_H_
