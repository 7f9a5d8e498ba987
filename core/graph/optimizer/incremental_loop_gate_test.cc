#include "core/graph/optimizer/incremental_loop_gate.h"

#include <cmath>
#include <vector>

#include "core/graph/optimizer/robust_se2_solver.h"
#include "core/graph/optimizer/robust_test_graph.h"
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
    if (IsOdometryEdge(g.problem.edges[k])) EXPECT_TRUE(r->keep[k]);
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

TEST(IncrementalLoopGateTest, InvalidOptionsAreRejected) {
  IncrementalLoopGateOptions options;
  options.accept_chi2 = -1.0;
  EXPECT_EQ(GateLoopsIncrementally(MakeTwoLapSquare().problem, options).status().code(),
            absl::StatusCode::kInvalidArgument);
  options = {};
  options.max_search_nodes = 0;
  EXPECT_FALSE(options.Validate().ok());
}

}  // namespace
}  // namespace loopmap
