// OdometryNoise: turns the robot's true incremental motion into what wheel
// odometry would report, with errors that accumulate like real odometry:
//   * a per-run translation scale error (wheel radius),
//   * a per-run rotation scale error (wheel base / gyro scale), which is what
//     makes a loop's odometry fail to close,
//   * a per-run heading bias per metre driven (unequal wheels),
//   * white noise on every step's translation and rotation, scaled by
//     sqrt(step length) so the result does not depend on the step size.
// All draws come from SimRandom(seed): the same (options, seed) and the same
// sequence of steps always give the same odometry.
//
// Thread-safety: not thread-safe (it owns a generator); one per trajectory.
#ifndef LOOPMAP_CLIENT_SIM_ODOMETRY_NOISE_H_
#define LOOPMAP_CLIENT_SIM_ODOMETRY_NOISE_H_

#include <cstdint>

#include "absl/status/status.h"
#include "client/sim/sim_random.h"
#include "core/types.h"

namespace loopmap::sim {

struct OdometryNoiseOptions {
  // Magnitudes of the per-run systematic errors. Each run draws a random
  // sign and a factor in [0.7, 1.3] for each, so every seed drifts by a
  // similar amount in a different way (a Gaussian draw would sometimes give
  // a near-perfect robot, which makes a useless test log).
  double translation_scale_error = 0.02;  // Fraction of distance.
  double rotation_scale_error = 0.035;    // Fraction of each turn.
  double heading_bias = 0.007;            // rad per metre driven.
  // White noise densities (per sqrt(metre) driven).
  double translation_noise = 0.01;  // m / sqrt(m), along and across track.
  double heading_noise = 0.008;     // rad / sqrt(m).

  // Magnitudes calibrated so the final position error on the default "loop"
  // route is about `drift_fraction` of the distance driven (see
  // simulator_test's drift measurement); every term scales linearly with it.
  static OdometryNoiseOptions ForDriftFraction(double drift_fraction);

  absl::Status Validate() const;
};

class OdometryNoise {
 public:
  // Requires options.Validate().ok().
  OdometryNoise(const OdometryNoiseOptions& options, uint64_t seed);

  // The odometry reading for a true motion T_prev_cur (a short step, robot
  // frame). Call once per step, in order.
  Pose2 Corrupt(const Pose2& T_prev_cur_true);

  double translation_scale() const { return translation_scale_; }
  double rotation_scale() const { return rotation_scale_; }
  double heading_bias_per_m() const { return heading_bias_per_m_; }

 private:
  OdometryNoiseOptions options_;
  SimRandom rng_;
  double translation_scale_;
  double rotation_scale_;
  double heading_bias_per_m_;
};

}  // namespace loopmap::sim

#endif  // LOOPMAP_CLIENT_SIM_ODOMETRY_NOISE_H_
