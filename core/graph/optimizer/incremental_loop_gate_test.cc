#include "core/graph/optimizer/incremental_loop_gate.h"
#include "core/graph/optimizer/path_chi2_tester.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "Eigen/LU"
#include "core/graph/optimizer/robust_se2_solver.h"
#include "core/graph/optimizer/robust_test_graph.h"
#include "core/graph/optimizer/se2_edge_cost.h"
#include "gtest/gtest.h"

namespace loopmap {
namespace {

// The two-lap square whose odometry turns 0.01 rad per step too far: after a
// lap the chained estimate is off by ~0.4 rad and metres, far beyond a loop's
// own information but within the odometry chain's stated uncertainty.
RobustTestGraph DriftingSquare() {
  RobustTestGraph g = MakeTwoLapSquare();
  for (Se2Edge& e : g.problem.edges) {
    if (IsOdometryEdge(e)) e.T_from_to.theta = WrapAngle(e.T_from_to.theta + 0.01);
  }
  return g;
}

// The synthetic graph's stated covariances are its noise model; the default
// variance-factor prior (0.1) is measured on real graphs, so these tests pin
// it to 1 unless they test the prior itself.
IncrementalLoopGateOptions TrustStated() {
  IncrementalLoopGateOptions options;
  options.variance_factor_prior = 1.0;
  return options;
}

TEST(IncrementalLoopGateTest, TrueLoopsAreAcceptedAndALonelyFalseOneRejected) {
  RobustTestGraph g = MakeTwoLapSquare();
  const size_t true_edges = g.problem.edges.size();
  g.problem.edges.push_back(RobustTestEdge(4, 24, {}, 100.0, 1000.0));  // 14 m off.
  absl::StatusOr<IncrementalLoopGateResult> r = GateLoopsIncrementally(g.problem, TrustStated());
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->decisions.size(), 41u);
  int previous = -1;
  for (const IncrementalLoopDecision& d : r->decisions) {
    EXPECT_GT(d.edge, previous);  // Edge order.
    previous = d.edge;
    EXPECT_EQ(d.accepted, d.edge < static_cast<int>(true_edges)) << d.edge << " chi2 " << d.chi2;
  }
  for (size_t k = 0; k < true_edges; ++k) {
    if (IsOdometryEdge(g.problem.edges[k])) {
      EXPECT_TRUE(r->keep[k]);
    }
  }
  EXPECT_GT(r->decisions.back().chi2, 100.0);
}

TEST(IncrementalLoopGateTest, ALoopClosingADriftedLapIsAcceptedThroughItsPathCovariance) {
  RobustTestGraph g = DriftingSquare();
  std::erase_if(g.problem.edges,
                [](const Se2Edge& e) { return !IsOdometryEdge(e) && e.from.value() != 60; });
  absl::StatusOr<IncrementalLoopGateResult> r = GateLoopsIncrementally(g.problem, TrustStated());
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->decisions.size(), 1u);
  const IncrementalLoopDecision& d = r->decisions[0];
  EXPECT_GT(d.own_chi2, 100.0);  // Its own information alone would reject it.
  EXPECT_LT(d.chi2, 16.27);
  EXPECT_TRUE(d.accepted);
  EXPECT_EQ(r->searches, 1);
  EXPECT_EQ(r->resolves, 1);
  // The re-solve pulled node 60 onto node 20's place.
  EXPECT_LT(Distance(r->poses[60], r->poses[20]), 0.2);
}

TEST(IncrementalLoopGateTest, LaterLoopsAreJudgedAgainstTheCorrectedEstimate) {
  RobustTestGraph g = DriftingSquare();
  absl::StatusOr<IncrementalLoopGateResult> r = GateLoopsIncrementally(g.problem, TrustStated());
  ASSERT_TRUE(r.ok()) << r.status();
  int accepted = 0, fast = 0;
  for (const IncrementalLoopDecision& d : r->decisions) {
    accepted += d.accepted ? 1 : 0;
    fast += d.own_chi2 < 16.27 ? 1 : 0;
  }
  // 39 of 40 measured: the graph's sigma0^2 falls to ~0.01 (its stated
  // odometry noise is 10x the true one), below what the 0.01 rad/step bias
  // leaves on one loop; the final re-check in outlier_rejection.h readmits.
  EXPECT_GE(accepted, 39);
  EXPECT_GE(fast, 30);  // After the first correction most pass on their own.
}

TEST(IncrementalLoopGateTest, AConsistentGroupContradictingTheGraphIsRejectedWhole) {
  RobustTestGraph g = MakeTwoLapSquare();
  const size_t true_edges = g.problem.edges.size();
  // Five mutually consistent false loops, all claiming a 3 m shift.
  for (int k = 0; k < 5; ++k) {
    g.problem.edges.push_back(RobustTestEdge(70 + k, 25 + k, {3.0, 0.0, 0.0}, 100.0, 1000.0));
  }
  absl::StatusOr<IncrementalLoopGateResult> r = GateLoopsIncrementally(g.problem, TrustStated());
  ASSERT_TRUE(r.ok()) << r.status();
  for (const IncrementalLoopDecision& d : r->decisions) {
    EXPECT_EQ(d.accepted, d.edge < static_cast<int>(true_edges)) << d.edge << " chi2 " << d.chi2;
  }
}

TEST(IncrementalLoopGateTest, AGroupsMembersAreRejectedAlongAnEarlierMembersPath) {
  RobustTestGraph g = MakeTwoLapSquare();
  absl::StatusOr<IncrementalLoopGateResult> clean =
      GateLoopsIncrementally(g.problem, TrustStated());
  ASSERT_TRUE(clean.ok()) << clean.status();
  const size_t true_edges = g.problem.edges.size();
  // Eight consecutive pairs beside the true loops 70 -> 30 ... 77 -> 37,
  // claiming a 1 m shift: each passes the covariance of the 40 odometry
  // steps between its ends, but the true loops tie the two places closer.
  for (int k = 0; k < 8; ++k) {
    Pose2 z = Between(g.truth[70 + k], g.truth[30 + k]);
    z.x += 1.0;
    g.problem.edges.push_back(RobustTestEdge(70 + k, 30 + k, z, 100.0, 1000.0));
  }
  absl::StatusOr<IncrementalLoopGateResult> r = GateLoopsIncrementally(g.problem, TrustStated());
  ASSERT_TRUE(r.ok()) << r.status();
  for (const IncrementalLoopDecision& d : r->decisions) {
    EXPECT_EQ(d.accepted, d.edge < static_cast<int>(true_edges)) << d.edge << " chi2 " << d.chi2;
    if (d.edge >= static_cast<int>(true_edges)) {
      EXPECT_GE(d.chi2, 16.27) << d.edge;
    }
  }
  EXPECT_EQ(r->chain_rejected, clean->chain_rejected);
  // A search's path, one or two odometry steps longer at each end, rejects
  // the next members; only every third needs a search of its own.
  EXPECT_EQ(clean->nearby_path_rejected, 0);
  EXPECT_EQ(r->nearby_path_rejected, 5);
  EXPECT_EQ(r->searches - clean->searches, 3);
}

TEST(IncrementalLoopGateTest, ASmallerVarianceFactorPriorRejectsTheDriftedLapClosure) {
  RobustTestGraph g = DriftingSquare();
  std::erase_if(g.problem.edges,
                [](const Se2Edge& e) { return !IsOdometryEdge(e) && e.from.value() != 60; });
  IncrementalLoopGateOptions options = TrustStated();
  options.variance_factor_prior = 0.1;  // Path covariance shrunk tenfold.
  absl::StatusOr<IncrementalLoopGateResult> r = GateLoopsIncrementally(g.problem, options);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->decisions.size(), 1u);
  EXPECT_FALSE(r->decisions[0].accepted);
  EXPECT_GT(r->decisions[0].chi2, 16.27);
  EXPECT_EQ(r->resolves, 0);
}

TEST(IncrementalLoopGateTest, PathChi2AtTheSolutionIsSmallForATrueLoopAndLargeForAFalseOne) {
  RobustTestGraph g = MakeTwoLapSquare();
  const int false_edge = static_cast<int>(g.problem.edges.size());
  g.problem.edges.push_back(RobustTestEdge(4, 24, {}, 100.0, 1000.0));
  std::vector<bool> keep(g.problem.edges.size(), true);
  keep[false_edge] = false;
  const int true_edge = false_edge - 1;  // The last true loop, also left out.
  keep[true_edge] = false;
  absl::StatusOr<std::vector<double>> chi2 =
      PathChi2AtSolution(g.problem, keep, g.truth, 1.0, {true_edge, false_edge}, TrustStated());
  ASSERT_TRUE(chi2.ok()) << chi2.status();
  EXPECT_LT((*chi2)[0], 1.0);
  EXPECT_GT((*chi2)[1], 100.0);
  EXPECT_FALSE(PathChi2AtSolution(g.problem, keep, g.truth, 1.0, {0}).ok());  // Kept edge.
}

// One tester over several keep sets and estimates must answer each call as
// a fresh PathChi2AtSolution does (no adjacency or cached covariance left
// from the previous call).
TEST(IncrementalLoopGateTest, PathChi2TesterAnswersEachCallAsAFreshOne) {
  const RobustTestGraph g = MakeTwoLapSquare();
  std::vector<int> loops;
  for (size_t k = 0; k < g.problem.edges.size(); ++k) {
    if (!IsOdometryEdge(g.problem.edges[k])) loops.push_back(static_cast<int>(k));
  }
  PathChi2Tester tester(g.problem, TrustStated());
  std::vector<Pose2> x = g.truth;
  for (int round = 0; round < 3; ++round) {
    // Round r keeps every loop but the first 10 * (r + 1) and tests those.
    std::vector<bool> keep(g.problem.edges.size(), true);
    std::vector<int> tested(loops.begin(), loops.begin() + 10 * (round + 1));
    for (int k : tested) keep[k] = false;
    x[50] = Compose(x[50], {0.05, 0.0, 0.02});  // A different estimate each round.
    absl::StatusOr<std::vector<double>> reused = tester.Chi2(keep, x, 0.5, tested);
    absl::StatusOr<std::vector<double>> fresh =
        PathChi2AtSolution(g.problem, keep, x, 0.5, tested, TrustStated());
    ASSERT_TRUE(reused.ok()) << reused.status();
    ASSERT_TRUE(fresh.ok()) << fresh.status();
    ASSERT_EQ(reused->size(), tested.size());
    for (size_t i = 0; i < tested.size(); ++i) {
      EXPECT_EQ((*reused)[i], (*fresh)[i]) << "round " << round << " loop " << tested[i];
    }
  }
  std::vector<bool> keep(g.problem.edges.size(), true);
  EXPECT_FALSE(tester.Chi2(keep, x, 0.5, {loops[0]}).ok());  // Kept edge.
}

TEST(IncrementalLoopGateTest, WindowedReSolvesDecideLikeFullOnesForLessWork) {
  RobustTestGraph g = DriftingSquare();
  const int true_edges = static_cast<int>(g.problem.edges.size());
  for (int k = 0; k < 5; ++k) {  // A consistent false group, as above.
    g.problem.edges.push_back(RobustTestEdge(70 + k, 25 + k, {3.0, 0.0, 0.0}, 100.0, 1000.0));
  }
  IncrementalLoopGateOptions full_options = TrustStated();
  full_options.windowed_resolves = false;
  absl::StatusOr<IncrementalLoopGateResult> windowed =
      GateLoopsIncrementally(g.problem, TrustStated());
  absl::StatusOr<IncrementalLoopGateResult> full = GateLoopsIncrementally(g.problem, full_options);
  ASSERT_TRUE(windowed.ok()) << windowed.status();
  ASSERT_TRUE(full.ok()) << full.status();
  // Not bit-identical (they test against different estimates): measured,
  // windowed accepts all 40 true loops, full 39 (see the test above).
  for (const auto* r : {&*windowed, &*full}) {
    int true_accepted = 0;
    for (const IncrementalLoopDecision& d : r->decisions) {
      if (d.edge >= true_edges) {
        EXPECT_FALSE(d.accepted) << "false loop " << d.edge;
      } else {
        true_accepted += d.accepted ? 1 : 0;
      }
    }
    EXPECT_GE(true_accepted, 39);
  }
  EXPECT_GE(windowed->full_resolves, 1);  // The first re-solve is full.
  EXPECT_LT(windowed->full_resolves, windowed->resolves);
  EXPECT_EQ(full->full_resolves, full->resolves);
  EXPECT_LT(windowed->freed_nodes, full->freed_nodes);
}

// The first correcting loop of the two-lap square arrives past its middle,
// so the graph cannot double again: that re-solve is full (it measures
// sigma0^2), none after it is.
TEST(IncrementalLoopGateTest, NoFullReSolveAfterTheFirstOnceTheGraphCannotDoubleAgain) {
  const RobustTestGraph g = DriftingSquare();
  IncrementalLoopGateOptions options = TrustStated();
  options.full_resolve_growth = 1.5;  // Without the rule: full again past node ~62.
  absl::StatusOr<IncrementalLoopGateResult> r = GateLoopsIncrementally(g.problem, options);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_GT(r->resolves, 1);
  EXPECT_EQ(r->full_resolves, 1);
}

// Sigma_ft by first-order propagation in each node's own frame along an
// explicit path (the recurrence the search's world-frame sums must equal).
Eigen::Matrix3d PropagateAlong(const Se2Problem& problem, const std::vector<Pose2>& x,
                               const std::vector<int>& nodes, const std::vector<int>& edges) {
  auto adjoint = [](const Pose2& T) {
    Eigen::Matrix3d ad;
    ad << std::cos(T.theta), -std::sin(T.theta), T.y, std::sin(T.theta), std::cos(T.theta), -T.x,
        0.0, 0.0, 1.0;
    return ad;
  };
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (size_t i = 0; i + 1 < nodes.size(); ++i) {
    const Se2Edge& edge = problem.edges[edges[i]];
    const Eigen::Matrix3d A = adjoint(Inverse(Between(x[nodes[i]], x[nodes[i + 1]])));
    const Eigen::Matrix3d C = edge.information.inverse();
    cov = A * cov * A.transpose() + (static_cast<int>(edge.to.value()) == nodes[i + 1]
                                         ? C
                                         : Eigen::Matrix3d(A * C * A.transpose()));
  }
  return cov;
}

TEST(IncrementalLoopGateTest, PathChi2EqualsOwnFramePropagationAlongTheLeastUncertainPath) {
  RobustTestGraph g = MakeTwoLapSquare();
  std::vector<bool> keep(g.problem.edges.size());
  int kept_loop = -1;
  for (size_t k = 0; k < g.problem.edges.size(); ++k) {
    const Se2Edge& e = g.problem.edges[k];
    keep[k] = IsOdometryEdge(e) || (e.from.value() == 41 && e.to.value() == 1);
    if (!IsOdometryEdge(e) && keep[k]) kept_loop = static_cast<int>(k);
  }
  ASSERT_GE(kept_loop, 0);
  // Queries off the truth by 0.2 m: 45 -> 3 is shortest through the kept
  // loop (45 .. 41 -> 1 .. 3), 12 -> 30 along odometry only.
  const int via_loop = static_cast<int>(g.problem.edges.size());
  g.problem.edges.push_back(RobustTestEdge(45, 3, {0.2, 0.0, 0.0}, 100.0, 1000.0));
  const int chain = via_loop + 1;
  g.problem.edges.push_back(RobustTestEdge(
      12, 30, Compose(Between(g.truth[12], g.truth[30]), {0.2, 0.0, 0.0}), 100.0, 1000.0));
  keep.push_back(false);
  keep.push_back(false);
  std::vector<Pose2> x = g.truth;
  x[45] = Compose(x[45], {0.0, 0.0, 0.3});  // Headings matter: the adjoints see them.
  absl::StatusOr<std::vector<double>> chi2 =
      PathChi2AtSolution(g.problem, keep, x, 0.5, {via_loop, chain}, TrustStated());
  ASSERT_TRUE(chi2.ok()) << chi2.status();

  auto odometry = [&](int a, int b) {  // Edge index of a <-> b, a and b adjacent.
    for (size_t k = 0; k < g.problem.edges.size(); ++k) {
      const Se2Edge& e = g.problem.edges[k];
      if (IsOdometryEdge(e) && std::min(e.from.value(), e.to.value()) == std::min(a, b) &&
          std::max(e.from.value(), e.to.value()) == std::max(a, b)) {
        return static_cast<int>(k);
      }
    }
    return -1;
  };
  std::vector<int> loop_nodes = {45, 44, 43, 42, 41, 1, 2, 3}, loop_edges;
  for (size_t i = 0; i + 1 < loop_nodes.size(); ++i) {
    loop_edges.push_back(loop_nodes[i] == 41 ? kept_loop
                                             : odometry(loop_nodes[i], loop_nodes[i + 1]));
  }
  std::vector<int> chain_nodes, chain_edges;
  for (int k = 12; k <= 30; ++k) chain_nodes.push_back(k);
  for (int k = 12; k < 30; ++k) chain_edges.push_back(odometry(k, k + 1));
  const int queries[2] = {via_loop, chain};
  const std::vector<int>* nodes[2] = {&loop_nodes, &chain_nodes};
  const std::vector<int>* edges[2] = {&loop_edges, &chain_edges};
  for (int q = 0; q < 2; ++q) {
    const Se2Edge& edge = g.problem.edges[queries[q]];
    const Eigen::Vector3d e = Se2EdgeError(edge, x[edge.from.value()], x[edge.to.value()]);
    const Eigen::Matrix3d S =
        edge.information.inverse() + PropagateAlong(g.problem, x, *nodes[q], *edges[q]);
    const double expected = e.dot(S.inverse() * e) / 0.5;
    EXPECT_NEAR((*chi2)[q], expected, 1e-9 * expected) << "query " << q;
  }
}

TEST(IncrementalLoopGateTest, InvalidOptionsAreRejected) {
  IncrementalLoopGateOptions options;
  options.accept_chi2 = -1.0;
  EXPECT_EQ(GateLoopsIncrementally(MakeTwoLapSquare().problem, options).status().code(),
            absl::StatusCode::kInvalidArgument);
  options = {};
  options.max_search_nodes = 0;
  EXPECT_FALSE(options.Validate().ok());
  options = {};
  options.full_resolve_growth = 1.0;
  EXPECT_FALSE(options.Validate().ok());
  options = {};
  options.resolve_window_margin = -1;
  EXPECT_FALSE(options.Validate().ok());
}

}  // namespace
}  // namespace loopmap
