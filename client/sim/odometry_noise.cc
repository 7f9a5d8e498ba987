#include "client/sim/odometry_noise.h"

#include <cmath>

namespace loopmap::sim {
namespace {

// +-[0.7, 1.3]: a systematic error of about the nominal size, either way.
double SignedFactor(SimRandom& rng) {
  const double magnitude = rng.Uniform(0.7, 1.3);
  return rng.Uniform() < 0.5 ? -magnitude : magnitude;
}

}  // namespace

OdometryNoiseOptions OdometryNoiseOptions::ForDriftFraction(double drift_fraction) {
  // The defaults are the magnitudes for drift_fraction = 0.055, calibrated on
  // "loop" over seeds 1..20 (simulator_test prints it): final error median
  // 5.6 %, range 3.4-7.4 %, seed 1 5.4 %. Drift is dominated by heading error
  // (~0.6 rad by the end) because the route stays within a 16 x 12 m world.
  const double k = drift_fraction / 0.055;
  OdometryNoiseOptions o;
  o.translation_scale_error *= k;
  o.rotation_scale_error *= k;
  o.heading_bias *= k;
  o.translation_noise *= k;
  o.heading_noise *= k;
  return o;
}

absl::Status OdometryNoiseOptions::Validate() const {
  for (double v : {translation_scale_error, rotation_scale_error, heading_bias, translation_noise,
                   heading_noise}) {
    if (!(v >= 0.0) || !std::isfinite(v)) {
      return absl::InvalidArgumentError(
          "OdometryNoiseOptions: every magnitude must be finite and >= 0");
    }
  }
  if (translation_scale_error > 0.2 || rotation_scale_error > 0.2) {
    return absl::InvalidArgumentError(
        "OdometryNoiseOptions: scale errors above 0.2 are not odometry any more");
  }
  return absl::OkStatus();
}

OdometryNoise::OdometryNoise(const OdometryNoiseOptions& options, uint64_t seed)
    : options_(options),
      rng_(seed),
      translation_scale_(1.0 + options.translation_scale_error * SignedFactor(rng_)),
      rotation_scale_(1.0 + options.rotation_scale_error * SignedFactor(rng_)),
      heading_bias_per_m_(options.heading_bias * SignedFactor(rng_)) {}

Pose2 OdometryNoise::Corrupt(const Pose2& T_prev_cur_true) {
  const double ds = std::hypot(T_prev_cur_true.x, T_prev_cur_true.y);
  const double sqrt_ds = std::sqrt(ds);
  Pose2 out;
  out.x = translation_scale_ * T_prev_cur_true.x +
          options_.translation_noise * sqrt_ds * rng_.Gaussian();
  out.y = translation_scale_ * T_prev_cur_true.y +
          options_.translation_noise * sqrt_ds * rng_.Gaussian();
  out.theta = WrapAngle(rotation_scale_ * T_prev_cur_true.theta + heading_bias_per_m_ * ds +
                        options_.heading_noise * sqrt_ds * rng_.Gaussian());
  return out;
}

}  // namespace loopmap::sim
