#include "core/graph/optimizer/edge_information.h"

#include <algorithm>
#include <cmath>

#include "Eigen/Eigenvalues"

namespace loopmap {

Eigen::Matrix3d EdgeInformation(const GraphEdge& edge, double min_sigma) {
  if (edge.information) {
    const std::array<double, 6>& u = *edge.information;
    Eigen::Matrix3d information;
    information << u[0], u[1], u[2],  //
        u[1], u[3], u[4],             //
        u[2], u[4], u[5];
    return information;
  }
  const double v = std::max(edge.variance, min_sigma);
  const double s = std::max(edge.theta_sigma, min_sigma);
  return Eigen::Vector3d(1.0 / (v * v), 1.0 / (v * v), 1.0 / (s * s)).asDiagonal();
}

std::optional<std::array<double, 6>> InformationFromCovariance(
    const std::array<double, 9>& covariance, double min_sigma) {
  const Eigen::Matrix3d C =
      Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(covariance.data());
  if (!C.allFinite()) return std::nullopt;
  const double scale = C.cwiseAbs().maxCoeff();
  if (!((C - C.transpose()).cwiseAbs().maxCoeff() <= 1e-9 * scale)) return std::nullopt;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(0.5 * (C + C.transpose()));
  if (eigen.info() != Eigen::Success || !(eigen.eigenvalues().minCoeff() >= 0.0)) {
    return std::nullopt;
  }
  const Eigen::Vector3d floored = eigen.eigenvalues().cwiseMax(min_sigma * min_sigma);
  const Eigen::Matrix3d information =
      eigen.eigenvectors() * floored.cwiseInverse().asDiagonal() * eigen.eigenvectors().transpose();
  return std::array<double, 6>{information(0, 0), information(0, 1), information(0, 2),
                               information(1, 1), information(1, 2), information(2, 2)};
}

void SetEdgeCovariance(const std::array<double, 9>& covariance, double min_sigma, GraphEdge& edge) {
  edge.variance = std::max(min_sigma, std::sqrt(std::max(covariance[0], covariance[4])));
  edge.theta_sigma = std::max(min_sigma, std::sqrt(covariance[8]));
  edge.information = InformationFromCovariance(covariance, min_sigma);
}

}  // namespace loopmap
