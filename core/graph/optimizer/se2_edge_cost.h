// Ceres cost functions for one g2o EDGE_SE2 (see se2_problem.h for the error).
//
// Both take two parameter blocks of size 3, (x, y, theta) of T_world_from and
// T_world_to, and return the whitened residual r = U e with U^T U = Omega
// (U = L^T of Omega's Cholesky factor), so 2 * Ceres cost = chi2 in g2o's
// convention. theta is a plain real: the residual wraps the angle difference,
// so headings may leave (-pi, pi] during a solve without changing the cost
// (wrap them afterwards).
//
//   Se2EdgeAnalyticCost  SizedCostFunction<3, 3, 3> with the hand-written Jacobian
//                        of se2_edge_linearizer.h; what Se2Optimizer uses.
//   Se2EdgeResidual      the same residual as a templated functor, for
//                        ceres::AutoDiffCostFunction (the plain reference solve
//                        and the Jacobian test).
//
// Thread-safety: both are immutable after construction; Evaluate may run
// concurrently (Ceres' num_threads).
#ifndef LOOPMAP_CORE_GRAPH_OPTIMIZER_SE2_EDGE_COST_H_
#define LOOPMAP_CORE_GRAPH_OPTIMIZER_SE2_EDGE_COST_H_

#include <cmath>

#include "Eigen/Cholesky"
#include "Eigen/Core"
#include "ceres/ceres.h"
#include "core/graph/optimizer/se2_edge_linearizer.h"
#include "core/graph/optimizer/se2_problem.h"

namespace loopmap {

// U with U^T U = information (upper triangular).
inline Eigen::Matrix3d SqrtInformation(const Eigen::Matrix3d& information) {
  return information.llt().matrixL().transpose();
}

// Wraps to (-pi, pi] for doubles and Jets alike (the derivative of the wrap is 1).
template <typename T>
T WrapAngleT(const T& a) {
  using std::floor;
  const T two_pi(2.0 * M_PI);
  return a - two_pi * floor((a + T(M_PI)) / two_pi);
}

class Se2EdgeAnalyticCost final : public ceres::SizedCostFunction<3, 3, 3> {
 public:
  explicit Se2EdgeAnalyticCost(const Se2Edge& edge)
      : linearizer_(edge.T_from_to), sqrt_information_(SqrtInformation(edge.information)) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const bool want_i = jacobians != nullptr && jacobians[0] != nullptr;
    const bool want_j = jacobians != nullptr && jacobians[1] != nullptr;
    Eigen::Vector3d e;
    Eigen::Matrix3d J_i, J_j;
    linearizer_.Evaluate(parameters[0], parameters[1], &e, want_i ? &J_i : nullptr,
                         want_j ? &J_j : nullptr);
    Eigen::Map<Eigen::Vector3d> r(residuals);
    r = sqrt_information_ * e;
    if (want_i) {
      Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> out(jacobians[0]);
      out = sqrt_information_ * J_i;
    }
    if (want_j) {
      Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> out(jacobians[1]);
      out = sqrt_information_ * J_j;
    }
    return true;
  }

 private:
  Se2EdgeLinearizer linearizer_;
  Eigen::Matrix3d sqrt_information_;
};

struct Se2EdgeResidual {
  explicit Se2EdgeResidual(const Se2Edge& edge)
      : T_from_to(edge.T_from_to), sqrt_information(SqrtInformation(edge.information)) {}

  template <typename T>
  bool operator()(const T* p_i, const T* p_j, T* residuals) const {
    using std::cos;
    using std::sin;
    const T c = cos(p_i[2]), s = sin(p_i[2]);
    const T dx = p_j[0] - p_i[0], dy = p_j[1] - p_i[1];
    const T qx = c * dx + s * dy - T(T_from_to.x);
    const T qy = -s * dx + c * dy - T(T_from_to.y);
    const T cz(std::cos(T_from_to.theta)), sz(std::sin(T_from_to.theta));
    Eigen::Matrix<T, 3, 1> e(cz * qx + sz * qy, -sz * qx + cz * qy,
                             WrapAngleT(p_j[2] - p_i[2] - T(T_from_to.theta)));
    Eigen::Map<Eigen::Matrix<T, 3, 1>> r(residuals);
    r = sqrt_information.cast<T>() * e;
    return true;
  }

  static ceres::CostFunction* Create(const Se2Edge& edge) {
    return new ceres::AutoDiffCostFunction<Se2EdgeResidual, 3, 3, 3>(new Se2EdgeResidual(edge));
  }

  Pose2 T_from_to;
  Eigen::Matrix3d sqrt_information;
};

}  // namespace loopmap

#endif  // LOOPMAP_CORE_GRAPH_OPTIMIZER_SE2_EDGE_COST_H_
