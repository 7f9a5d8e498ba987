// DriftOdometry: corrupts a keyframe odometry trajectory the way ordinary
// wheel odometry drifts, so laser loop closing can be evaluated on logs whose
// odometry was already corrected (the CARMEN "corrected" logs: their ODOM is
// within centimetres of the corrected poses).
//
// Each keyframe-to-keyframe motion (dx, dy, dtheta) in the previous
// keyframe's frame, of length d = hypot(dx, dy), becomes, at level F:
//     dx' = dx (1 + s) + n_x,   dy' = dy (1 + s) + n_y,   n ~ N(0, (F d)^2)
//     dtheta' = dtheta + b d + n_theta,
//         n_theta ~ N(0, (F d / 2)^2 + (F dtheta)^2)
// with, per run, a scale bias s ~ N(0, F^2) (wheel radius) and a heading bias
// b ~ N(0, (F / 10)^2) rad per metre (wheel radius mismatch over the track),
// then re-chained from the first pose. At F = 0.05 this puts the three dev
// logs metres (rigid alignment) from the corrected poses, depending on the
// seed: the range of a robot on ordinary wheel odometry (tests/
// carmen_eval_test.cc prints the odometry RMSE of every run).
//
// The random numbers come from std::mt19937_64 and a Box-Muller transform of
// its own (std::normal_distribution differs between standard libraries), so
// a (level, seed) pair gives the same trajectory on every platform.
//
// Thread-safety: a pure function.
#ifndef LOOPMAP_CLIENT_DATASETS_ODOMETRY_DRIFT_H_
#define LOOPMAP_CLIENT_DATASETS_ODOMETRY_DRIFT_H_

#include <cstdint>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/types.h"

namespace loopmap {

struct OdometryDriftOptions {
  // Default 0: the odometry as given. The level F above; 0.02 is good wheel
  // odometry, 0.05 ordinary, 0.1 poor.
  double level = 0.0;
  // Default 1. Seeds the per-run biases and the per-step noise.
  uint64_t seed = 1;

  // INVALID_ARGUMENT naming "odometry drift" unless 0 <= level <= 0.5.
  absl::Status Validate() const;
};

// `T_odom_robot` with each motion corrupted as above; the first pose is kept.
// Level 0 returns the input unchanged. INVALID_ARGUMENT for bad options.
absl::StatusOr<std::vector<Pose2>> DriftOdometry(const std::vector<Pose2>& T_odom_robot,
                                                 const OdometryDriftOptions& options);

}  // namespace loopmap

#endif  // LOOPMAP_CLIENT_DATASETS_ODOMETRY_DRIFT_H_
