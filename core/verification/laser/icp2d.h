// RegisterScans: point-to-line ICP (PLICP, Censi ICRA 2008; ALGORITHMS.md 5.2)
// between two 2-D laser scans, with a registration covariance (5.3).
//
// Model: T = T_reference_sensor maps a sensor point p to q = R(theta) p + t in
// the reference scan's frame. Each iteration:
//  1. correspondences: for every sensor point, the nearest reference point j1
//     within the current correspondence distance, and j2 = whichever of its
//     beam neighbours j1 - 1, j1 + 1 is closer to q, provided j1-j2 is a
//     segment (adjacent beams, both returns, at most max_segment_length_m
//     apart). n = the unit normal of the line fitted to j1's chain of
//     neighbours within normal_radius_m (the j1-j2 segment normal when fewer
//     than 3 points qualify); e = n^T (q - p_j1). The fit departs from csm,
//     which uses the two-point segment: near the scanner adjacent returns are
//     ~2 cm apart and 1 cm range noise turns their segment normal arbitrarily.
//  2. trimming (csm): drop |e| > min(quantile(|e|, outliers_max_perc),
//     outliers_adaptive_mult * quantile(|e|, outliers_adaptive_order)),
//     floored at residual_floor_m so a near-perfect fit keeps its points; then
//     "doubles": of several sensor points on one j1, drop those more than 3x
//     farther than the nearest.
//  3. one Gauss-Newton step on sum e^2 with J = [n_x, n_y, n^T dR/dtheta p]
//     (e is linear in t and nearly so in theta, so this is close to csm's
//     exact per-iteration solution).
// A step below (epsilon_xy_m, epsilon_theta_rad), or one that changes the
// residuals by less than epsilon_residual_m RMS (sqrt(d^T J^T J d / n)),
// converges the current level;
// the correspondence distance then halves from initial_correspondence_dist_m
// down to final_correspondence_dist_m, and convergence at the final level
// ends the registration. Coarse-to-fine widens PLICP's basin (it needs a good
// guess: odometry, or the Scan Context yaw with zero translation).
//
// Covariance of (t_x, t_y, theta) of T_reference_sensor, t in the reference
// frame: the Hessian-only form sigma^2 (J^T J)^-1 (5.3) with sigma^2 the
// residual variance sum e^2 / (n - 3), floored at residual_floor_m^2. Known to
// be overconfident (correlated errors, ignored data-association error), so it
// is multiplied by covariance_inflation, its eigenvalues are capped at
// max_variance, and a floor diag(min_sigma_xy_m^2, min_sigma_xy_m^2,
// min_sigma_theta_rad^2) is added. In a corridor J^T J is nearly singular
// along the axis, so the variance there is large (up to the cap) while the
// cross-axis variance stays small; `information_condition` reports it.
//
// Outcomes are values: `converged` and `accepted` with a `reason` ("rejected:
// overlap 0.21 < 0.50"); nothing here fails. Pure and thread-safe.
#ifndef LOOPMAP_CORE_VERIFICATION_LASER_ICP2D_H_
#define LOOPMAP_CORE_VERIFICATION_LASER_ICP2D_H_

#include <cstdint>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "absl/status/status.h"
#include "absl/types/span.h"
#include "core/types.h"

namespace loopmap {

// The returns of one scan as points in the sensor frame, in beam order.
struct LaserPoints {
  std::vector<Eigen::Vector2d> points;
  std::vector<int32_t> beam;  // Beam index of each point, strictly increasing.
};

// Beam i at bearing angle_min + i * angle_increment; readings <= 0, >=
// max_range_m or non-finite are skipped.
LaserPoints ScanToPoints(double angle_min, double angle_increment, absl::Span<const float> ranges,
                         double max_range_m = 40.0);

// Every k-th point of `in`, the smallest k leaving at most max_points (all
// of them when max_points <= 0 or there are no more). A 360-beam scan costs
// ICP twice what a 180-beam one does for the same fit.
LaserPoints DecimatePoints(const LaserPoints& in, int max_points);

struct Icp2dOptions {
  // Default 100. Iterations over all levels.
  int max_iterations = 100;
  // Default 1.5 m. First-level correspondence distance: covers the residual
  // translation of a revisit < 1 m plus a half-sector yaw error at ~8 m.
  double initial_correspondence_dist_m = 1.5;
  // Default 0.3 m. Last level; also the distance for `overlap_ratio`.
  double final_correspondence_dist_m = 0.3;
  // Defaults 1e-4 m / 1e-4 rad (csm).
  double epsilon_xy_m = 1e-4;
  double epsilon_theta_rad = 1e-4;
  // Default 1e-3 m. In a corridor the unconstrained direction random-walks as
  // correspondences change; a step that moves residuals by < 1 mm RMS ends it.
  double epsilon_residual_m = 1e-3;
  // Defaults 0.95 / 0.7 / 2.0 (csm), see trimming above.
  double outliers_max_perc = 0.95;
  double outliers_adaptive_order = 0.7;
  double outliers_adaptive_mult = 2.0;
  bool remove_doubles = true;
  // Default 1.0 m. Longer gaps between neighbouring returns are depth jumps,
  // not surfaces.
  double max_segment_length_m = 1.0;
  // Default 0.25 m. Radius of the local line fit for normals; larger smooths
  // noise but rounds corners.
  double normal_radius_m = 0.25;
  // Default 0.01 m (csm's range sigma). Floor of the trimming limit and of
  // the residual sigma.
  double residual_floor_m = 0.01;
  // Default 0.1 m. A sensor point whose |e| is below this (with a
  // correspondence at the final level) counts towards overlap_ratio.
  double inlier_distance_m = 0.1;
  // Defaults 1.5 m / 0.5 rad (revisits are < 1 m apart). Larger corrections from the guess are
  // treated as divergence (not converged).
  double max_linear_correction_m = 1.5;
  double max_angular_correction_rad = 0.5;
  // Covariance shaping, see above. Defaults 4, 100 m^2 / rad^2, 0.01 m,
  // 0.002 rad.
  double covariance_inflation = 4.0;
  double max_variance = 100.0;
  double min_sigma_xy_m = 0.01;
  double min_sigma_theta_rad = 0.002;
  // Acceptance, tuned on intel and aces (tools/laser_eval_main.cc) for zero
  // accepted closures > 2 m: overlap 0.6 / residual 0.05 accepted 109 of 2021
  // false candidates on intel; 0.8 / 0.03 / condition 0.1 accepted none.
  // converged, at least min_correspondences, overlap_ratio >= min_overlap,
  // mean |e| <= max_mean_residual_m, information_condition >=
  // min_information_condition.
  int min_correspondences = 40;
  // Default 0.1. Reject when information_condition is below this: a
  // corridor registers well across its axis and arbitrarily along it.
  double min_information_condition = 0.1;
  double min_overlap = 0.8;
  double max_mean_residual_m = 0.03;

  // INVALID_ARGUMENT unless every value is finite and in range
  // (0 < final <= initial distance, quantiles in (0, 1], ...).
  absl::Status Validate() const;
};

struct Icp2dResult {
  Pose2 T_reference_sensor;  // The estimate (the guess if nothing ran).
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity() * 100.0;  // (x, y, theta).
  int sensor_points = 0;                                             // Returns in the sensor scan.
  int correspondences = 0;       // After trimming, final iteration.
  double overlap_ratio = 0.0;    // Inlier sensor points / sensor_points.
  double mean_residual_m = 0.0;  // Mean |e| over the trimmed correspondences.
  // min / max eigenvalue of the translational block of J^T J: ~0 in a corridor.
  double information_condition = 0.0;
  int iterations = 0;
  bool converged = false;
  bool accepted = false;
  std::string reason;  // "accepted: ..." or why not.
};

// Registers `sensor` against `reference` from the guess T_reference_sensor.
// Invalid options or too few points give accepted == false with the reason.
Icp2dResult RegisterScans(const LaserPoints& reference, const LaserPoints& sensor,
                          const Pose2& T_reference_sensor_guess, const Icp2dOptions& options = {});

// How two registered scans agree along each other's beams (free-space
// consistency). Each point of `seen` is moved into the frame of `viewer` by
// T_viewer_seen and compared with the viewer's return at the nearest bearing
// (within 1.5 beam spacings, that beam and its two neighbours): it `agrees`
// when one of those returns lies within `tolerance_m` of its range, and
// `violates` when all of them lie more than tolerance_m beyond it: the viewer
// saw through the place where `seen` has a surface. Points at bearings the
// viewer did not measure (outside its field of view, no return) are not
// `visible`. A correct registration of a revisit has few violations (the
// world changed little); a wrong one, even with a good one-way ICP overlap
// (a corridor shifted by a door spacing), has many.
struct ScanAgreement {
  int visible = 0;
  int agree = 0;
  int violate = 0;
  double agree_ratio() const { return visible > 0 ? static_cast<double>(agree) / visible : 0.0; }
  double violation_ratio() const {
    return visible > 0 ? static_cast<double>(violate) / visible : 0.0;
  }
};

ScanAgreement AgreementAlongBeams(const LaserPoints& viewer, const LaserPoints& seen,
                                  const Pose2& T_viewer_seen, double tolerance_m);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_VERIFICATION_LASER_ICP2D_H_
