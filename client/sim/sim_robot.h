// SimRobot: a robot body in a World -- its true pose, and the raw odometry a
// real robot would integrate, corrupted by OdometryNoise.
//
// Moves are "turn in place, then drive straight": the truth follows the
// command exactly and the odometry integrates the corrupted sub-steps (so the
// noise is step-size invariant, as in the scripted simulator). Odometry starts
// at the identity; a robot started at the world origin facing +x has its
// odometry frame equal to the world frame.
//
// Thread-safety: not thread-safe (it owns a noise generator).
#ifndef LOOPMAP_CLIENT_SIM_SIM_ROBOT_H_
#define LOOPMAP_CLIENT_SIM_SIM_ROBOT_H_

#include <cstdint>

#include "client/sim/odometry_noise.h"
#include "core/types.h"

namespace loopmap::sim {

struct SimRobotOptions {
  // Positional odometry drift as a fraction of distance: the paper's visual
  // odometry measured 5.64 %. The noise model is calibrated on scripted
  // routes, so a given run scatters around it.
  double drift_fraction = 0.0564;
  double step_m = 0.05;        // Odometry integration sub-step while driving.
  double turn_step_rad = 0.1;  // ... and while turning in place.
};

class SimRobot {
 public:
  // Requires OdometryNoiseOptions::ForDriftFraction(options.drift_fraction)
  // to validate.
  SimRobot(const SimRobotOptions& options, uint64_t seed, const Pose2& T_world_start = {});

  // Turns by `relative_heading` (robot frame), then drives `distance_m`
  // straight ahead. The caller checks the way is clear.
  void Move(double relative_heading, double distance_m);

  const Pose2& T_world_robot() const { return T_world_robot_; }
  const Pose2& T_odom_robot() const { return T_odom_robot_; }
  double distance_m() const { return distance_m_; }  // True distance driven.

 private:
  void Step(const Pose2& T_prev_cur);

  SimRobotOptions options_;
  OdometryNoise noise_;
  Pose2 T_world_robot_;
  Pose2 T_odom_robot_;
  double distance_m_ = 0.0;
};

}  // namespace loopmap::sim

#endif  // LOOPMAP_CLIENT_SIM_SIM_ROBOT_H_
