#include "client/sim/sim_robot.h"

#include <algorithm>
#include <cmath>

#include "client/sim/sim_random.h"

namespace loopmap::sim {

SimRobot::SimRobot(const SimRobotOptions& options, uint64_t seed, const Pose2& T_world_start)
    : options_(options),
      // Mixed like the scripted simulator's, so seed N gives the same noise
      // parameters in both.
      noise_(OdometryNoiseOptions::ForDriftFraction(options.drift_fraction), MixSeed(seed)),
      T_world_robot_(T_world_start) {}

void SimRobot::Step(const Pose2& T_prev_cur) {
  T_world_robot_ = Compose(T_world_robot_, T_prev_cur);
  T_odom_robot_ = Compose(T_odom_robot_, noise_.Corrupt(T_prev_cur));
}

void SimRobot::Move(double relative_heading, double distance_m) {
  const double turn = WrapAngle(relative_heading);
  const int turn_steps =
      std::max(1, static_cast<int>(std::ceil(std::abs(turn) / options_.turn_step_rad)));
  if (std::abs(turn) > 1e-12) {
    for (int i = 0; i < turn_steps; ++i) Step({0.0, 0.0, turn / turn_steps});
  }
  if (distance_m <= 0.0) return;
  const int steps = std::max(1, static_cast<int>(std::ceil(distance_m / options_.step_m)));
  for (int i = 0; i < steps; ++i) Step({distance_m / steps, 0.0, 0.0});
  distance_m_ += distance_m;
}

}  // namespace loopmap::sim
