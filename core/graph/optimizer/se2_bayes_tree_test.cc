#include "core/graph/optimizer/se2_bayes_tree.h"

#include <algorithm>
#include <random>

#include "Eigen/Cholesky"
#include "gtest/gtest.h"

namespace loopmap {
namespace {

// A random positive semi-definite factor over `keys` (rank 3 per key pair,
// like a linearized edge) with a random gradient.
HessianFactor RandomFactor(std::vector<int> keys, std::mt19937& rng) {
  std::normal_distribution<double> n01;
  const int dim = 3 * static_cast<int>(keys.size());
  Eigen::MatrixXd J(3, dim);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < dim; ++c) J(r, c) = n01(rng);
  HessianFactor f;
  f.keys = std::move(keys);
  f.H = J.transpose() * J;
  f.g = Eigen::VectorXd::NullaryExpr(dim, [&] { return n01(rng); });
  return f;
}

// -H^-1 g of the sum of `factors` over `n` variables, densely.
Eigen::VectorXd DenseSolve(int n, const std::vector<HessianFactor>& factors) {
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(3 * n, 3 * n);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(3 * n);
  for (const HessianFactor& f : factors) {
    for (size_t a = 0; a < f.keys.size(); ++a) {
      g.segment<3>(3 * f.keys[a]) += f.g.segment<3>(3 * static_cast<int>(a));
      for (size_t b = 0; b < f.keys.size(); ++b) {
        H.block<3, 3>(3 * f.keys[a], 3 * f.keys[b]) +=
            f.H.block<3, 3>(3 * static_cast<int>(a), 3 * static_cast<int>(b));
      }
    }
  }
  return H.llt().solve(-g);
}

double MaxError(const std::vector<Eigen::Vector3d>& delta, const Eigen::VectorXd& reference) {
  double worst = 0;
  for (size_t k = 0; k < delta.size(); ++k) {
    worst = std::max(
        worst, (delta[k] - reference.segment<3>(3 * static_cast<int>(k))).cwiseAbs().maxCoeff());
  }
  return worst;
}

TEST(Se2BayesTreeTest, ReeliminatedTopWithOrphansSolvesLikeADenseSystem) {
  std::mt19937 rng(5);
  const int n = 30;
  // A chain with a few loops and a prior on variable 0: positive definite.
  std::vector<HessianFactor> factors;
  factors.push_back(RandomFactor({0}, rng));
  factors.back().H += Eigen::Matrix3d::Identity();
  for (int k = 0; k + 1 < n; ++k) {
    factors.push_back(RandomFactor({k, k + 1}, rng));
    factors.back().H += Eigen::MatrixXd::Identity(6, 6) * 0.1;
  }
  for (auto [a, b] : {std::pair{2, 17}, {5, 25}, {11, 29}}) {
    factors.push_back(RandomFactor({a, b}, rng));
  }
  Se2BayesTree tree;
  tree.Grow(n);
  std::vector<int> ordering(n);
  for (int k = 0; k < n; ++k) ordering[static_cast<size_t>(k)] = k;
  std::vector<const HessianFactor*> pointers;
  for (const HessianFactor& f : factors) pointers.push_back(&f);
  ASSERT_TRUE(tree.Eliminate(ordering, pointers, {}).ok());
  std::vector<Eigen::Vector3d> delta(n, Eigen::Vector3d::Zero());
  EXPECT_EQ(tree.Solve(0.0, &delta), n);
  EXPECT_LT(MaxError(delta, DenseSolve(n, factors)), 1e-9);

  // A new factor on 8 and 20: remove their cliques and ancestors, then
  // re-eliminate the factors inside the top, the new one and the orphans'
  // marginals, in a different order.
  factors.push_back(RandomFactor({8, 20}, rng));
  std::vector<int> top, orphans;
  tree.RemoveTop({8, 20}, &top, &orphans);
  ASSERT_FALSE(orphans.empty());
  ASSERT_LT(top.size(), static_cast<size_t>(n));
  std::vector<bool> in_top(n, false);
  for (int v : top) in_top[static_cast<size_t>(v)] = true;
  pointers.clear();
  for (const HessianFactor& f : factors) {
    if (std::all_of(f.keys.begin(), f.keys.end(), [&](int k) { return in_top[k]; })) {
      pointers.push_back(&f);
    }
  }
  for (int o : orphans) pointers.push_back(&tree.Marginal(o));
  std::reverse(top.begin(), top.end());
  ASSERT_TRUE(tree.Eliminate(top, pointers, orphans).ok());
  // Exact back-substitution re-solves the top and whatever its change reaches.
  EXPECT_GE(tree.Solve(0.0, &delta), static_cast<int>(top.size()));
  EXPECT_LT(MaxError(delta, DenseSolve(n, factors)), 1e-9);
  for (int v = 0; v < n; ++v) EXPECT_TRUE(tree.Contains(v)) << v;
}

TEST(Se2BayesTreeTest, DenseBlockBecomesOneClique) {
  // Four mutually connected variables: each later front adds nothing, so
  // they share one clique (and one Cholesky).
  std::mt19937 rng(3);
  std::vector<HessianFactor> factors;
  for (int a = 0; a < 4; ++a) {
    factors.push_back(RandomFactor({a}, rng));
    factors.back().H += Eigen::Matrix3d::Identity();
    for (int b = a + 1; b < 4; ++b) factors.push_back(RandomFactor({a, b}, rng));
  }
  std::vector<const HessianFactor*> pointers;
  for (const HessianFactor& f : factors) pointers.push_back(&f);
  Se2BayesTree tree;
  tree.Grow(4);
  ASSERT_TRUE(tree.Eliminate({0, 1, 2, 3}, pointers, {}).ok());
  EXPECT_EQ(tree.num_cliques(), 1);
  std::vector<Eigen::Vector3d> delta(4, Eigen::Vector3d::Zero());
  tree.Solve(0.0, &delta);
  EXPECT_LT(MaxError(delta, DenseSolve(4, factors)), 1e-9);
}

TEST(Se2BayesTreeTest, VariableWithoutFactorIsInternalError) {
  std::mt19937 rng(1);
  const HessianFactor f = RandomFactor({0}, rng);
  Se2BayesTree tree;
  tree.Grow(2);
  const absl::Status status = tree.Eliminate({0, 1}, {&f}, {});
  EXPECT_EQ(status.code(), absl::StatusCode::kInternal);
  EXPECT_NE(status.message().find("variable 1"), absl::string_view::npos) << status;
}

}  // namespace
}  // namespace loopmap
