#include "core/graph/optimizer/edge_information.h"

#include "Eigen/LU"
#include "gtest/gtest.h"

namespace loopmap {
namespace {

TEST(EdgeInformationTest, SigmasWithoutAStatedInformation) {
  GraphEdge edge;
  edge.variance = 0.5;
  edge.theta_sigma = 0.1;
  const Eigen::Matrix3d information = EdgeInformation(edge, 1e-6);
  EXPECT_TRUE(information.isApprox(Eigen::Vector3d(4.0, 4.0, 100.0).asDiagonal().toDenseMatrix()));
  edge.variance = 0.0;  // Floored, not infinite.
  EXPECT_DOUBLE_EQ(EdgeInformation(edge, 1e-3)(0, 0), 1e6);
}

TEST(EdgeInformationTest, AStatedCovarianceIsInvertedWithItsCorrelations) {
  // Anisotropic and correlated, as intel's edges and a scan matcher's are.
  const std::array<double, 9> covariance = {0.04,   0.01,  0.002,  0.01,  0.09,
                                            -0.003, 0.002, -0.003, 0.0025};
  const std::optional<std::array<double, 6>> upper = InformationFromCovariance(covariance, 1e-6);
  ASSERT_TRUE(upper.has_value());
  GraphEdge edge;
  edge.information = upper;
  const Eigen::Matrix3d C =
      Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(covariance.data());
  EXPECT_LT((EdgeInformation(edge, 1e-6) * C - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(),
            1e-12);
  // The sigmas do not enter once an information is stated.
  edge.variance = 100.0;
  EXPECT_LT((EdgeInformation(edge, 1e-6) * C - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(),
            1e-12);
}

TEST(EdgeInformationTest, ZeroVarianceIsFlooredAndBadCovariancesRefused) {
  const std::optional<std::array<double, 6>> sure =
      InformationFromCovariance({0.01, 0, 0, 0, 0.01, 0, 0, 0, 0.0}, 1e-3);
  ASSERT_TRUE(sure.has_value());
  EXPECT_NEAR((*sure)[0], 100.0, 1e-9);
  EXPECT_NEAR((*sure)[5], 1e6, 1e-3);
  // Not symmetric, not positive semi-definite, not finite.
  EXPECT_FALSE(InformationFromCovariance({0.01, 0.005, 0, 0, 0.01, 0, 0, 0, 0.01}, 1e-6));
  EXPECT_FALSE(InformationFromCovariance({0.01, 0.02, 0, 0.02, 0.01, 0, 0, 0, 0.01}, 1e-6));
  EXPECT_FALSE(InformationFromCovariance({NAN, 0, 0, 0, 0.01, 0, 0, 0, 0.01}, 1e-6));
}

}  // namespace
}  // namespace loopmap

namespace loopmap {
namespace {

// A stated covariance on an edge: per-axis sigmas (the larger of x and y),
// floored, and its whole inverse; a refused covariance leaves the sigmas.
TEST(SetEdgeCovarianceTest, StatesSigmasPerAxisAndTheWholeInformation) {
  GraphEdge edge;
  SetEdgeCovariance({0.04, 0.01, 0, 0.01, 0.01, 0, 0, 0, 1e-10}, 0.001, edge);
  EXPECT_NEAR(edge.variance, 0.2, 1e-12);
  EXPECT_NEAR(edge.theta_sigma, 0.001, 1e-12);  // Floored.
  ASSERT_TRUE(edge.information.has_value());
  EXPECT_NEAR((*edge.information)[1], -0.01 / (0.04 * 0.01 - 0.01 * 0.01), 1e-6);
  GraphEdge bad;
  SetEdgeCovariance({0.04, 0.02, 0, 0, 0.01, 0, 0, 0, 0.01}, 0.001, bad);  // Not symmetric.
  EXPECT_FALSE(bad.information.has_value());
  EXPECT_NEAR(bad.variance, 0.2, 1e-12);
}

}  // namespace
}  // namespace loopmap
