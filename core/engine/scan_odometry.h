// FuseScanOdometry: the motion between a robot's consecutive laser keyframes
// from its wheel odometry AND the registration of the two scans, fused by
// information, as graph-based laser SLAM builds its chain (Kümmerle et al.
// 2009: raw odometry alone drifts metres; scan-matched, centimetres).
//
// The odometry's motion z_o with covariance C_o (the robot's stated one, or
// the 6 %/m model's sigmas) seeds point-to-line ICP of the current scan
// against the previous one (registration covariance C_i). When the
// registration is accepted and agrees with the odometry, i.e. its innovation
// d = z_i - z_o (in z_o's frame, g2o's measurement-frame convention) has
// d^T (C_o + C_i)^-1 d <= max_chi2, the edge becomes
//     x = z_o + (I_o + I_i)^-1 I_i d,    C = (I_o + I_i)^-1,   I = C^-1,
// the product of the two Gaussians. Along a corridor's axis the registration
// knows nothing (its covariance there is at the cap), so the odometry keeps
// that direction and the scans fix the rest. A registration that fails or
// contradicts the odometry leaves the odometry as it was; the reason says
// which.
//
// Pure and thread-safe.
#ifndef LOOPMAP_CORE_ENGINE_SCAN_ODOMETRY_H_
#define LOOPMAP_CORE_ENGINE_SCAN_ODOMETRY_H_

#include <optional>
#include <string>

#include "Eigen/Core"
#include "absl/status/status.h"
#include "core/graph/pose_graph.h"
#include "core/types.h"
#include "core/verification/laser/icp2d.h"

namespace loopmap {

struct ScanOdometryOptions {
  // Default true. False keeps the odometry's motion for every laser keyframe.
  bool enabled = true;
  // Consecutive keyframes are 0.5 m / 0.35 rad apart and see mostly the same
  // walls, so the fit starts within the odometry's few centimetres and needs
  // no corridor condition (the covariance carries the degeneracy instead).
  Icp2dOptions icp = ConsecutiveIcpOptions();
  // Default 200 points (every k-th return above that), as for loops.
  int max_query_points = 200;
  // Default 100 (10 sigma): a registration this far from the odometry, given
  // both covariances, is a wrong fit, and the odometry is kept. Not the 99.9 %
  // quantile 16.27: real odometry is worse than the 6 %/m model says (the
  // CARMEN logs' ODOM between keyframes against their corrected poses), so
  // 16.27 refused a large share of intel's registrations, and a chain of
  // fused and unfused edges whose information disagrees bent its map. 100
  // still refuses a fit that contradicts a right odometry
  // (scan_odometry_test). tests/carmen_eval_test.cc's table shows the map
  // RMSE at this default; bench/laser_keyframe_bench counts the fused pairs
  // (fused_pairs of pairs).
  double max_chi2 = 100.0;
  // Default 0.1. A registration whose translational information is this
  // ill-conditioned (Icp2dResult::information_condition: a corridor) says
  // nothing along its weak axis, whatever its Hessian claims: its variance
  // there is set to the cap, so the odometry keeps that direction.
  double min_axis_condition = 0.1;

  static Icp2dOptions ConsecutiveIcpOptions() {
    Icp2dOptions options;
    options.initial_correspondence_dist_m = 0.5;
    options.max_linear_correction_m = 0.5;
    options.max_angular_correction_rad = 0.3;
    options.min_overlap = 0.6;
    options.max_mean_residual_m = 0.05;
    options.min_information_condition = 0.0;
    // Consecutive registrations are off the corrected poses by a median
    // 2.5-3.4 cm and 0.004-0.008 rad on the dev logs (p95 8-14 cm): the
    // Hessian's centimetre (its floor 1 cm / 0.002 rad) was 5x too sure.
    options.min_sigma_xy_m = 0.03;
    options.min_sigma_theta_rad = 0.01;
    return options;
  }

  // INVALID_ARGUMENT naming the field.
  absl::Status Validate() const;
};

struct MotionEstimate {
  Pose2 T_prev_robot;
  // Over (x, y, theta) in the measurement frame (g2o's convention).
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();
};

struct ScanOdometryResult {
  // Set when the registration was accepted and agreed with the odometry.
  std::optional<MotionEstimate> fused;
  double chi2 = 0.0;     // Of the registration against the odometry.
  double overlap = 0.0;  // The registration's.
  std::string reason;    // Why it was fused or not.
};

ScanOdometryResult FuseScanOdometry(const LaserPoints& previous, const LaserPoints& current,
                                    const MotionEstimate& odometry,
                                    const ScanOdometryOptions& options);

// The same on an odometry edge: its motion and information (stated, or from
// its sigmas, floored at min_sigma) are the odometry; when fused, the edge
// takes the fused motion and covariance (SetEdgeCovariance).
ScanOdometryResult FuseScanIntoEdge(const LaserPoints& previous, const LaserPoints& current,
                                    const ScanOdometryOptions& options, double min_sigma,
                                    GraphEdge& edge);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_ENGINE_SCAN_ODOMETRY_H_
