#include "core/engine/scan_odometry.h"

#include <array>
#include <cmath>

#include "Eigen/Cholesky"
#include "Eigen/Eigenvalues"
#include "Eigen/LU"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "base/status_macros.h"
#include "core/graph/optimizer/edge_information.h"

namespace loopmap {

absl::Status ScanOdometryOptions::Validate() const {
  LM_RETURN_IF_ERROR(icp.Validate());
  if (max_query_points < 0) {
    return absl::InvalidArgumentError("scan_odometry.max_query_points must be >= 0");
  }
  if (!(max_chi2 > 0)) return absl::InvalidArgumentError("scan_odometry.max_chi2 must be > 0");
  return absl::OkStatus();
}

namespace {

// Rotation of the translation block (and its cross terms) by -theta: a
// covariance of t in the previous node's frame, stated in the frame of a
// measurement at heading theta.
Eigen::Matrix3d IntoMeasurementFrame(const Eigen::Matrix3d& covariance, double theta) {
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  r(0, 0) = std::cos(theta);
  r(0, 1) = std::sin(theta);
  r(1, 0) = -std::sin(theta);
  r(1, 1) = std::cos(theta);
  return r * covariance * r.transpose();
}

// `covariance` with the translation direction it is least sure of made to
// know nothing (variance `cap`, no correlation), the other kept.
Eigen::Matrix3d WithoutWeakAxis(const Eigen::Matrix3d& covariance, double cap) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eigen(covariance.topLeftCorner<2, 2>());
  const Eigen::Vector2d weak = eigen.eigenvectors().col(1);  // Largest variance.
  const Eigen::Vector2d strong = eigen.eigenvectors().col(0);
  // Keep what the strong axis and the heading say, and their correlation.
  Eigen::Matrix3d basis = Eigen::Matrix3d::Identity();
  basis.topLeftCorner<2, 1>() = strong;
  basis.block<2, 1>(0, 1) = weak;
  Eigen::Matrix3d in_basis = basis.transpose() * covariance * basis;
  in_basis(1, 1) = cap;
  in_basis(0, 1) = in_basis(1, 0) = 0.0;
  in_basis(1, 2) = in_basis(2, 1) = 0.0;
  return basis * in_basis * basis.transpose();
}

}  // namespace

ScanOdometryResult FuseScanOdometry(const LaserPoints& previous, const LaserPoints& current,
                                    const MotionEstimate& odometry,
                                    const ScanOdometryOptions& options) {
  ScanOdometryResult out;
  if (!options.enabled) {
    out.reason = "scan odometry off";
    return out;
  }
  const LaserPoints sensor = DecimatePoints(current, options.max_query_points);
  const Icp2dResult icp = RegisterScans(previous, sensor, odometry.T_prev_robot, options.icp);
  out.overlap = icp.overlap_ratio;
  if (!icp.accepted) {
    out.reason = absl::StrCat("odometry kept: registration ", icp.reason);
    return out;
  }
  const Pose2& z_o = odometry.T_prev_robot;
  const Pose2& z_i = icp.T_reference_sensor;
  // The registration as an error of the odometry, in z_o's frame.
  const Pose2 d_pose = Between(z_o, z_i);
  const Eigen::Vector3d d(d_pose.x, d_pose.y, d_pose.theta);
  Eigen::Matrix3d c_icp = icp.covariance;
  if (icp.information_condition < options.min_axis_condition)
    c_icp = WithoutWeakAxis(c_icp, options.icp.max_variance);
  const Eigen::Matrix3d c_i = IntoMeasurementFrame(c_icp, z_o.theta);
  const Eigen::Matrix3d& c_o = odometry.covariance;
  const Eigen::LDLT<Eigen::Matrix3d> sum(c_o + c_i);
  out.chi2 = d.dot(sum.solve(d));
  if (!(out.chi2 <= options.max_chi2)) {
    out.reason = absl::StrFormat(
        "odometry kept: registration contradicts it, chi2 %.1f > %.2f (%.3f m, %.3f rad off)",
        out.chi2, options.max_chi2, std::hypot(d.x(), d.y()), d.z());
    return out;
  }
  const Eigen::Matrix3d i_o = c_o.inverse();
  const Eigen::Matrix3d i_i = c_i.inverse();
  const Eigen::Matrix3d fused_covariance = (i_o + i_i).inverse();
  const Eigen::Vector3d step = fused_covariance * (i_i * d);
  MotionEstimate fused;
  fused.T_prev_robot = Compose(z_o, Pose2{step.x(), step.y(), step.z()});
  fused.covariance = 0.5 * (fused_covariance + fused_covariance.transpose());
  out.fused = fused;
  out.reason = absl::StrFormat("fused with the scan registration: overlap %.2f, chi2 %.2f",
                               icp.overlap_ratio, out.chi2);
  return out;
}

ScanOdometryResult FuseScanIntoEdge(const LaserPoints& previous, const LaserPoints& current,
                                    const ScanOdometryOptions& options, double min_sigma,
                                    GraphEdge& edge) {
  MotionEstimate odometry;
  odometry.T_prev_robot = edge.T_from_to;
  odometry.covariance = EdgeInformation(edge, min_sigma).inverse();
  ScanOdometryResult result = FuseScanOdometry(previous, current, odometry, options);
  if (!result.fused) return result;
  edge.T_from_to = result.fused->T_prev_robot;
  std::array<double, 9> covariance;
  Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(covariance.data()) =
      result.fused->covariance;
  SetEdgeCovariance(covariance, min_sigma, edge);
  return result;
}

}  // namespace loopmap
