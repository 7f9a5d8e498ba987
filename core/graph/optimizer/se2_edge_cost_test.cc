#include "core/graph/optimizer/se2_edge_cost.h"

#include <memory>
#include <random>

#include "ceres/numeric_diff_cost_function.h"
#include "gtest/gtest.h"

namespace loopmap {
namespace {

// An anisotropic, coupled information matrix, so a missing R_z^T shows.
Eigen::Matrix3d RandomInformation(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::Matrix3d a;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) a(r, c) = u(rng);
  return a * a.transpose() + 0.5 * Eigen::Matrix3d::Identity();
}

struct Evaluation {
  Eigen::Vector3d residual;
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> J_i, J_j;
};

Evaluation Evaluate(const ceres::CostFunction& cost, const double* p_i, const double* p_j) {
  Evaluation out;
  const double* params[2] = {p_i, p_j};
  double* jacobians[2] = {out.J_i.data(), out.J_j.data()};
  EXPECT_TRUE(cost.Evaluate(params, out.residual.data(), jacobians));
  return out;
}

// The autodiff functor wrapped for NumericDiffCostFunction (double only).
struct NumericResidual {
  explicit NumericResidual(const Se2Edge& edge) : residual(edge) {}
  bool operator()(const double* p_i, const double* p_j, double* r) const {
    return residual(p_i, p_j, r);
  }
  Se2EdgeResidual residual;
};

TEST(Se2EdgeAnalyticCostTest, JacobianMatchesAutoAndNumericDiffAtRandomPoints) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> pos(-10.0, 10.0), ang(-3.0, 3.0);
  for (int trial = 0; trial < 200; ++trial) {
    Se2Edge edge{NodeId(0),
                 NodeId(1),
                 EdgeKind::kLoop,
                 {pos(rng) * 0.2, pos(rng) * 0.2, ang(rng)},
                 RandomInformation(rng)};
    const double p_i[3] = {pos(rng), pos(rng), ang(rng)};
    const double p_j[3] = {pos(rng), pos(rng), ang(rng)};
    const Se2EdgeAnalyticCost analytic(edge);
    std::unique_ptr<ceres::CostFunction> autodiff(Se2EdgeResidual::Create(edge));
    ceres::NumericDiffCostFunction<NumericResidual, ceres::CENTRAL, 3, 3, 3> numeric(
        new NumericResidual(edge));
    const Evaluation a = Evaluate(analytic, p_i, p_j);
    const Evaluation b = Evaluate(*autodiff, p_i, p_j);
    const Evaluation n = Evaluate(numeric, p_i, p_j);
    const double scale = 1.0 + b.J_i.cwiseAbs().maxCoeff();
    EXPECT_LT((a.residual - b.residual).cwiseAbs().maxCoeff(), 1e-12 * scale) << trial;
    EXPECT_LT((a.J_i - b.J_i).cwiseAbs().maxCoeff(), 1e-12 * scale) << trial;
    EXPECT_LT((a.J_j - b.J_j).cwiseAbs().maxCoeff(), 1e-12 * scale) << trial;
    EXPECT_LT((a.J_i - n.J_i).cwiseAbs().maxCoeff(), 1e-6 * scale) << trial;
    EXPECT_LT((a.J_j - n.J_j).cwiseAbs().maxCoeff(), 1e-6 * scale) << trial;
  }
}

TEST(Se2EdgeAnalyticCostTest, SquaredResidualIsG2oChi2) {
  std::mt19937 rng(7);
  const Se2Edge edge{
      NodeId(0), NodeId(1), EdgeKind::kLoop, {1.0, -0.5, 0.7}, RandomInformation(rng)};
  const Pose2 a{0.3, 0.2, -1.0}, b{1.5, -0.4, 2.5};
  const double p_i[3] = {a.x, a.y, a.theta}, p_j[3] = {b.x, b.y, b.theta};
  const double* params[2] = {p_i, p_j};
  Eigen::Vector3d r;
  ASSERT_TRUE(Se2EdgeAnalyticCost(edge).Evaluate(params, r.data(), nullptr));
  const Eigen::Vector3d e = Se2EdgeError(edge, a, b);
  EXPECT_NEAR(r.squaredNorm(), e.dot(edge.information * e), 1e-10);
}

}  // namespace
}  // namespace loopmap
