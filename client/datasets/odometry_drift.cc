#include "client/datasets/odometry_drift.h"

#include <cmath>
#include <numbers>
#include <optional>
#include <random>

#include "absl/strings/str_format.h"

namespace loopmap {

absl::Status OdometryDriftOptions::Validate() const {
  if (!(level >= 0.0 && level <= 0.5)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("odometry drift must be in [0, 0.5], got %g", level));
  }
  return absl::OkStatus();
}

namespace {

// Standard normal draws by Box-Muller on the engine's 53-bit uniforms.
class Gaussian {
 public:
  explicit Gaussian(uint64_t seed) : engine_(seed) {}
  double operator()(double sigma) {
    if (!spare_) {
      double u1 = 0.0;
      while (u1 <= 0.0) u1 = Uniform();
      const double u2 = Uniform();
      const double r = std::sqrt(-2.0 * std::log(u1));
      spare_ = r * std::sin(2.0 * std::numbers::pi * u2);
      return sigma * r * std::cos(2.0 * std::numbers::pi * u2);
    }
    const double z = *spare_;
    spare_.reset();
    return sigma * z;
  }

 private:
  double Uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  std::mt19937_64 engine_;
  std::optional<double> spare_;
};

}  // namespace

absl::StatusOr<std::vector<Pose2>> DriftOdometry(const std::vector<Pose2>& T_odom_robot,
                                                 const OdometryDriftOptions& options) {
  if (absl::Status status = options.Validate(); !status.ok()) return status;
  if (options.level == 0.0 || T_odom_robot.size() < 2) return T_odom_robot;
  const double f = options.level;
  Gaussian gaussian(options.seed);
  const double scale_bias = gaussian(f);
  const double heading_bias_per_m = gaussian(f / 10.0);
  std::vector<Pose2> out = T_odom_robot;
  for (size_t i = 1; i < T_odom_robot.size(); ++i) {
    const Pose2 motion = Between(T_odom_robot[i - 1], T_odom_robot[i]);
    const double d = std::hypot(motion.x, motion.y);
    Pose2 drifted;
    drifted.x = motion.x * (1.0 + scale_bias) + gaussian(f * d);
    drifted.y = motion.y * (1.0 + scale_bias) + gaussian(f * d);
    drifted.theta = WrapAngle(motion.theta + heading_bias_per_m * d +
                              gaussian(std::hypot(0.5 * f * d, f * motion.theta)));
    out[i] = Compose(out[i - 1], drifted);
  }
  return out;
}

}  // namespace loopmap
