// RegisterPoints3d: the rigid transform between two sets of corresponding
// 3-D points with outliers, by RANSAC over 3-point samples with the
// closed-form Umeyama fit (paper §4.5: "RANSAC + Umeyama on SURF matches with
// 3-D points from the omni stereo"; ALGORITHMS.md 4), refitted on all
// inliers, then projected to the plane for the pose graph.
//
// Convention: target_k ~ R * source_k + t, so with the query keyframe's
// points as source and the matched node's as target the result is
// T_matched_query. Points are in the robot's body frame (x forward, y left,
// z up): the planar pose is (t_x, t_y, yaw of R about z).
//
// The covariance is the registration's own, not a constant: Gauss-Newton's
// (J^T J)^-1 for (x, y, yaw) over the inliers, scaled by their residual
// variance, floored by `min_sigma_m` / `min_sigma_rad` (a perfect fit of few
// points is not perfect knowledge).
//
// Guarantees: deterministic (seeded sampling); the inputs are not modified.
// Thread-safety: a pure function.
#ifndef LOOPMAP_CORE_VERIFICATION_RIGID_RIGID_REGISTRATION_H_
#define LOOPMAP_CORE_VERIFICATION_RIGID_RIGID_REGISTRATION_H_

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/types.h"

namespace loopmap {

struct RigidRegistrationOptions {
  // Default 0.2 m: about 3x stereo depth noise at a few metres (ALGORITHMS.md
  // 4). A correspondence is an inlier within this distance after the fit.
  double inlier_threshold_m = 0.2;
  // Default 0.99 and 1000: RANSAC stops once the best consensus makes more
  // samples pointless at this confidence, or at the cap.
  double confidence = 0.99;
  int max_iterations = 1000;
  // Default 12. Accept only with at least this many inliers.
  int min_inliers = 12;
  // Default 0.02 m^2. A sample triangle smaller than this (collinear or
  // coincident points) fixes no rotation and is skipped.
  double min_sample_area_m2 = 0.02;
  // Defaults 0.02 m and 0.005 rad: floors of the reported sigmas.
  double min_sigma_m = 0.02;
  double min_sigma_rad = 0.005;
  uint32_t seed = 1;
  // INVALID_ARGUMENT naming the field when one is out of range.
  absl::Status Validate() const;
};

struct RigidRegistration {
  bool accepted = false;
  int inliers = 0;
  double rmse_m = 0.0;  // Over the inliers, after the refit.
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Pose2 planar;                        // (t_x, t_y, yaw of R).
  std::array<double, 9> covariance{};  // Row-major 3x3 over (x, y, yaw).
  std::vector<int> inlier_indices;     // Into the inputs, ascending.
  int iterations = 0;
  std::string reason;  // "accepted: 34 inliers of 50, rmse 0.04 m".
};

// INVALID_ARGUMENT when the sets differ in size, hold a non-finite point, or
// the options are invalid. Fewer than 3 points, or no non-degenerate sample,
// is a rejected result, not an error.
absl::StatusOr<RigidRegistration> RegisterPoints3d(const std::vector<Eigen::Vector3d>& source,
                                                   const std::vector<Eigen::Vector3d>& target,
                                                   const RigidRegistrationOptions& options = {});

}  // namespace loopmap

#endif  // LOOPMAP_CORE_VERIFICATION_RIGID_RIGID_REGISTRATION_H_
