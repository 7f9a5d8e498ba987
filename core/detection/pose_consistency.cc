#include "core/detection/pose_consistency.h"

#include "Eigen/Dense"

namespace loopmap {

PoseInnovation PoseInnovationOf(const Pose2& T_predicted, const Pose2& T_measured,
                                const std::array<double, 9>& measured_covariance, double sigma_p,
                                double sigma_theta) {
  PoseInnovation innovation;
  innovation.error = Between(T_measured, T_predicted);
  innovation.error.theta = WrapAngle(innovation.error.theta);
  Eigen::Matrix3d covariance =
      Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(measured_covariance.data());
  covariance = 0.5 * (covariance + covariance.transpose()).eval();
  covariance +=
      Eigen::Vector3d(sigma_p * sigma_p, sigma_p * sigma_p, sigma_theta * sigma_theta).asDiagonal();
  const Eigen::Vector3d e(innovation.error.x, innovation.error.y, innovation.error.theta);
  innovation.mahalanobis_sq = e.dot(covariance.ldlt().solve(e));
  return innovation;
}

}  // namespace loopmap
