#include "core/graph/optimizer/incremental_smoother.h"

#include <cmath>
#include <limits>
#include <optional>
#include <random>
#include <string>

#include "Eigen/Cholesky"
#include "core/graph/optimizer/robust_test_graph.h"
#include "core/graph/optimizer/se2_optimizer.h"
#include "core/graph/optimizer/testing/batch_optimum.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace loopmap {
namespace {

using ::testing::HasSubstr;

// Streams `problem` node by node as the server would see it: each node with
// the edges to older nodes, placed where odometry from the current estimate
// of its predecessor puts it, perturbed by `guess_noise` (seeded) so the
// linear systems are not trivial. `after_update` runs after each update.
template <typename Callback>
void Stream(const Se2Problem& problem, IncrementalSmoother& smoother, double guess_noise,
            Callback after_update) {
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, guess_noise);
  std::vector<std::vector<Se2Edge>> arriving(problem.poses.size());
  for (const Se2Edge& e : problem.edges) {
    arriving[static_cast<size_t>(std::max(e.from.value(), e.to.value()))].push_back(e);
  }
  for (size_t n = 1; n < problem.poses.size(); ++n) {
    Pose2 guess = smoother.Estimate(NodeId(static_cast<int64_t>(n) - 1));
    for (const Se2Edge& e : arriving[n]) {
      if (e.from.value() + 1 == e.to.value()) guess = Compose(guess, e.T_from_to);
    }
    guess = {guess.x + noise(rng), guess.y + noise(rng), WrapAngle(guess.theta + noise(rng))};
    absl::StatusOr<IncrementalUpdateSummary> summary = smoother.Update({guess}, arriving[n]);
    ASSERT_TRUE(summary.ok()) << "node " << n << ": " << summary.status();
    after_update(*summary);
  }
}

// The Gauss-Newton step of the whole graph at the smoother's linearization
// points, by a dense batch solve over nodes 1 .. n-1 (node 0 fixed).
std::vector<Eigen::Vector3d> BatchLinearDelta(const IncrementalSmoother& smoother) {
  const int n = smoother.num_nodes();
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(3 * (n - 1), 3 * (n - 1));
  Eigen::VectorXd g = Eigen::VectorXd::Zero(3 * (n - 1));
  for (const Se2Edge& edge : smoother.edges()) {
    Eigen::Vector3d e;
    Eigen::Matrix3d J[2];
    Se2EdgeLinearizer(edge.T_from_to)
        .Evaluate(smoother.LinearizationPoint(edge.from).data(),
                  smoother.LinearizationPoint(edge.to).data(), &e, &J[0], &J[1]);
    const int64_t node[2] = {edge.from.value(), edge.to.value()};
    for (int a = 0; a < 2; ++a) {
      if (node[a] == 0) continue;
      const int ra = 3 * static_cast<int>(node[a] - 1);
      g.segment<3>(ra) += J[a].transpose() * edge.information * e;
      for (int b = 0; b < 2; ++b) {
        if (node[b] == 0) continue;
        H.block<3, 3>(ra, 3 * static_cast<int>(node[b] - 1)) +=
            J[a].transpose() * edge.information * J[b];
      }
    }
  }
  const Eigen::VectorXd d = H.ldlt().solve(-g);
  std::vector<Eigen::Vector3d> delta(static_cast<size_t>(n), Eigen::Vector3d::Zero());
  for (int k = 1; k < n; ++k) delta[static_cast<size_t>(k)] = d.segment<3>(3 * (k - 1));
  return delta;
}

double MaxDeltaError(const IncrementalSmoother& smoother) {
  const std::vector<Eigen::Vector3d> batch = BatchLinearDelta(smoother);
  double worst = 0;
  for (int k = 0; k < smoother.num_nodes(); ++k) {
    worst = std::max(
        worst, (smoother.Delta(NodeId(k)) - batch[static_cast<size_t>(k)]).cwiseAbs().maxCoeff());
  }
  return worst;
}

TEST(IncrementalSmootherTest, StreamedGraphReachesTheBatchOptimumAfterConverge) {
  const RobustTestGraph g = MakeTwoLapSquare();
  absl::StatusOr<IncrementalSmoother> smoother = IncrementalSmoother::Create(Pose2{});
  ASSERT_TRUE(smoother.ok());
  Stream(g.problem, *smoother, 0.02, [](const IncrementalUpdateSummary&) {});
  // The reference solved tighter than Se2OptimizerOptions' defaults, whose
  // 1e-8 function tolerance leaves the poses ~1e-6 m short of the optimum.
  Se2OptimizerOptions tight;  // From the spanning tree: the problem's poses are zeros.
  tight.function_tolerance = testing::TightOptimizerOptions().function_tolerance;
  tight.parameter_tolerance = testing::TightOptimizerOptions().parameter_tolerance;
  absl::StatusOr<Se2OptimizerResult> batch = OptimizeSe2(g.problem, tight);
  ASSERT_TRUE(batch.ok());
  absl::StatusOr<IncrementalConvergeSummary> converged = smoother->Converge();
  ASSERT_TRUE(converged.ok());
  EXPECT_TRUE(converged->converged);
  EXPECT_LE(converged->final_chi2, converged->initial_chi2);
  EXPECT_NEAR(converged->final_chi2, batch->summary.final_chi2, 1e-9 * batch->summary.final_chi2);
  EXPECT_NEAR(smoother->Chi2(), Se2Chi2(g.problem, batch->poses), 1e-9 * batch->summary.final_chi2);
  const std::vector<Pose2> poses = smoother->Estimate();
  ASSERT_EQ(poses.size(), batch->poses.size());
  for (size_t k = 0; k < poses.size(); ++k) {
    EXPECT_NEAR(poses[k].x, batch->poses[k].x, 1e-7) << k;
    EXPECT_NEAR(poses[k].y, batch->poses[k].y, 1e-7) << k;
    EXPECT_NEAR(WrapAngle(poses[k].theta - batch->poses[k].theta), 0.0, 1e-8) << k;
  }
}

// A second robot's first node is an anchor: until a loop ties the two robots
// its chain is a tree of its own, and afterwards the smoother converges to
// the batch optimum with both first nodes fixed, as loopmapd's batch solve
// fixes them.
TEST(IncrementalSmootherTest, AnchoredSecondRobotConvergesToTheBatchWithBothFixed) {
  RobustTestGraph g = MakeTwoLapSquare();
  absl::StatusOr<IncrementalSmoother> smoother = IncrementalSmoother::Create(Pose2{});
  ASSERT_TRUE(smoother.ok());
  Stream(g.problem, *smoother, 0.02, [](const IncrementalUpdateSummary&) {});
  const std::vector<Pose2> robot_a = smoother->Estimate();

  // Robot B drives the first side of the square again from the truth of
  // node 3, with noisy odometry; from its fourth node on it sees robot A's
  // first-lap nodes.
  const int first_b = smoother->num_nodes();
  const int start = 3, steps = 6;
  std::mt19937 rng(5);
  std::normal_distribution<double> n_xy(0.0, 0.02), n_th(0.0, 0.005);
  Se2Problem full = g.problem;
  full.poses.push_back(g.truth[start]);
  full.fixed = {NodeId(0), NodeId(first_b)};
  ASSERT_TRUE(smoother->Update({g.truth[start]}, {}, {NodeId(first_b)}).ok());
  for (int k = 1; k <= steps; ++k) {
    const int b = first_b + k;
    Pose2 z = Between(g.truth[start + k - 1], g.truth[start + k]);
    z = {z.x + n_xy(rng), z.y + n_xy(rng), WrapAngle(z.theta + n_th(rng))};
    std::vector<Se2Edge> edges = {RobustTestEdge(b - 1, b, z, 100.0, 1000.0)};
    if (k >= 4) {
      edges.push_back(RobustTestEdge(start + k, b, Between(g.truth[start + k], g.truth[start + k]),
                                     100.0, 1000.0));
    }
    const Pose2 guess = Compose(smoother->Estimate(NodeId(b - 1)), z);
    ASSERT_TRUE(smoother->Update({guess}, edges).ok()) << "node " << b;
    full.poses.push_back(guess);
    for (const Se2Edge& e : edges) full.edges.push_back(e);
    if (k < 4) {
      // Not tied yet: robot A's estimate is untouched.
      for (size_t n = 0; n < robot_a.size(); ++n) {
        ASSERT_EQ(smoother->Estimate(NodeId(static_cast<int64_t>(n))), robot_a[n]) << n;
      }
    }
  }
  EXPECT_EQ(smoother->Estimate(NodeId(first_b)), g.truth[start]);  // Held bit for bit.

  full.poses = smoother->Estimate();
  absl::StatusOr<Se2OptimizerResult> batch = OptimizeSe2(full, testing::TightOptimizerOptions());
  ASSERT_TRUE(batch.ok());
  ASSERT_TRUE(smoother->Converge().ok());
  EXPECT_NEAR(smoother->Chi2(), batch->summary.final_chi2, 1e-9 * batch->summary.final_chi2);
  const std::vector<Pose2> poses = smoother->Estimate();
  for (size_t k = 0; k < poses.size(); ++k) {
    EXPECT_NEAR(poses[k].x, batch->poses[k].x, 1e-7) << k;
    EXPECT_NEAR(poses[k].y, batch->poses[k].y, 1e-7) << k;
  }
  EXPECT_EQ(poses[static_cast<size_t>(first_b)], g.truth[start]);
}

TEST(IncrementalSmootherTest, WithoutRelinearizationDeltaIsTheBatchLinearSolve) {
  IncrementalSmootherOptions options;
  options.relinearize_translation = std::numeric_limits<double>::infinity();
  options.relinearize_rotation = std::numeric_limits<double>::infinity();
  options.wildfire_threshold = 0.0;
  absl::StatusOr<IncrementalSmoother> smoother = IncrementalSmoother::Create(Pose2{}, options);
  ASSERT_TRUE(smoother.ok());
  double worst = 0;
  // Large guess noise so deltas are O(0.1-1) and an error cannot hide.
  Stream(MakeTwoLapSquare().problem, *smoother, 0.1, [&](const IncrementalUpdateSummary&) {
    worst = std::max(worst, MaxDeltaError(*smoother));
  });
  EXPECT_LT(worst, 1e-9);
  EXPECT_GT(smoother->Delta(NodeId(40)).norm(), 1e-2);  // The test saw real corrections.
}

TEST(IncrementalSmootherTest, AfterRelinearizationDeltaIsStillTheExactSolveAtTheNewPoints) {
  // Low thresholds so many variables move their linearization points, and
  // exact back-substitution: the tree must then equal a fresh elimination at
  // the mixed linearization points, orphans and all. Budget 0 relinearizes
  // everything past the thresholds; 12 defers most of it.
  for (const int budget : {0, 12}) {
    IncrementalSmootherOptions options;
    options.relinearize_translation = 0.01;
    options.relinearize_rotation = 0.01;
    options.relinearize_top_budget = budget;
    options.wildfire_threshold = 0.0;
    absl::StatusOr<IncrementalSmoother> smoother = IncrementalSmoother::Create(Pose2{}, options);
    ASSERT_TRUE(smoother.ok());
    double worst = 0;
    int relinearized = 0, deferred = 0;
    const Se2Problem problem = MakeTwoLapSquare().problem;
    Stream(problem, *smoother, 0.1, [&](const IncrementalUpdateSummary& summary) {
      worst = std::max(worst, MaxDeltaError(*smoother));
      relinearized += summary.relinearized;
      deferred += summary.deferred;
      // Relinearization only ever fills the top up to the budget.
      if (budget > 0 && summary.relinearized > 0) {
        EXPECT_LE(summary.top_variables, budget);
      }
    });
    EXPECT_LT(worst, 1e-9) << "budget " << budget;
    EXPECT_GT(relinearized, 20) << "budget " << budget;  // The check exercised relinearization.
    if (budget > 0) {
      EXPECT_GT(deferred, 0);
    } else {
      EXPECT_EQ(deferred, 0);
    }
  }
}

TEST(IncrementalSmootherTest, WildfireApproximationStaysNearTheExactSolve) {
  IncrementalSmootherOptions options;
  options.relinearize_translation = std::numeric_limits<double>::infinity();
  options.relinearize_rotation = std::numeric_limits<double>::infinity();
  options.wildfire_threshold = 1e-3;
  absl::StatusOr<IncrementalSmoother> smoother = IncrementalSmoother::Create(Pose2{}, options);
  ASSERT_TRUE(smoother.ok());
  double worst = 0;
  Stream(MakeTwoLapSquare().problem, *smoother, 0.1, [&](const IncrementalUpdateSummary&) {
    worst = std::max(worst, MaxDeltaError(*smoother));
  });
  // Skipped changes are each below 1e-3 but can add up along the tree.
  EXPECT_LT(worst, 0.05);
}

class BadInputTest : public ::testing::Test {
 protected:
  void SetUp() override {
    absl::StatusOr<IncrementalSmoother> created = IncrementalSmoother::Create(Pose2{});
    ASSERT_TRUE(created.ok());
    smoother_.emplace(*std::move(created));
    const RobustTestGraph g = MakeTwoLapSquare();
    for (int n = 1; n <= 3; ++n) {
      ASSERT_TRUE(smoother_
                      ->Update({Pose2{double(n), 0.1, 0.0}},
                               {RobustTestEdge(n - 1, n, Pose2{1, 0, 0}, 100, 1000)})
                      .ok());
    }
    before_ = smoother_->Estimate();
    chi2_ = smoother_->Chi2();
  }

  // The update is rejected naming `what`, and nothing changed.
  void ExpectRejected(const std::vector<Pose2>& poses, const std::vector<Se2Edge>& edges,
                      const std::string& what) {
    const absl::StatusOr<IncrementalUpdateSummary> result = smoother_->Update(poses, edges);
    ASSERT_FALSE(result.ok());
    EXPECT_EQ(result.status().code(), absl::StatusCode::kInvalidArgument);
    EXPECT_THAT(std::string(result.status().message()), HasSubstr(what));
    EXPECT_EQ(smoother_->num_nodes(), 4);
    EXPECT_EQ(smoother_->edges().size(), 3u);
    EXPECT_EQ(smoother_->Estimate(), before_);
    EXPECT_EQ(smoother_->Chi2(), chi2_);
  }

  std::optional<IncrementalSmoother> smoother_;
  std::vector<Pose2> before_;
  double chi2_ = 0;
};

TEST_F(BadInputTest, UnknownNodeIsRejectedByEdgeAndNode) {
  ExpectRejected(
      {Pose2{4, 0, 0}},
      {RobustTestEdge(3, 4, {1, 0, 0}, 100, 1000), RobustTestEdge(9, 4, {1, 0, 0}, 100, 1000)},
      "new edge 1 (9 -> 4) names node 9, unknown");
}

TEST_F(BadInputTest, NonPositiveDefiniteInformationIsRejected) {
  Se2Edge edge = RobustTestEdge(1, 3, {2, 0, 0}, 100, 1000);
  edge.information(2, 2) = -1.0;
  ExpectRejected({}, {edge}, "new edge 0 (1 -> 3) has an information matrix that is not positive");
}

TEST_F(BadInputTest, NonFiniteNumbersAreRejectedByField) {
  Se2Edge edge = RobustTestEdge(3, 4, {1, 0, 0}, 100, 1000);
  ExpectRejected({Pose2{4, 0, std::nan("")}}, {edge}, "new node 4 has a non-finite initial theta");
  edge.T_from_to.y = std::numeric_limits<double>::infinity();
  ExpectRejected({Pose2{4, 0, 0}}, {edge}, "new edge 0 (3 -> 4) has a non-finite T_from_to.y");
}

TEST_F(BadInputTest, NewNodeWithoutEdgeToTheGraphIsRejected) {
  ExpectRejected({Pose2{4, 0, 0}, Pose2{5, 0, 0}}, {RobustTestEdge(3, 4, {1, 0, 0}, 100, 1000)},
                 "new node 5 has no path of new edges to the existing graph");
}

TEST_F(BadInputTest, AnchorThatIsNotANewNodeIsRejected) {
  const absl::StatusOr<IncrementalUpdateSummary> result = smoother_->Update(
      {Pose2{4, 0, 0}}, {RobustTestEdge(3, 4, Pose2{1, 0, 0}, 100, 1000)}, {NodeId(2)});
  ASSERT_FALSE(result.ok());
  EXPECT_THAT(std::string(result.status().message()), HasSubstr("anchor 2 is not a new node"));
  EXPECT_EQ(smoother_->num_nodes(), 4);
  EXPECT_EQ(smoother_->Estimate(), before_);
}

TEST_F(BadInputTest, ValidUpdateAfterRejectionsStillWorks) {
  ExpectRejected({}, {RobustTestEdge(2, 2, {0, 0, 0}, 100, 1000)}, "joins node 2 to itself");
  ASSERT_TRUE(smoother_->Update({}, {RobustTestEdge(0, 3, {3, 0, 0}, 100, 1000)}).ok());
  EXPECT_EQ(smoother_->edges().size(), 4u);
  EXPECT_LT(smoother_->Chi2(), 1e-12);  // Consistent measurements: a linear problem.
}

TEST(IncrementalSmootherOptionsTest, ValidateNamesTheField) {
  IncrementalSmootherOptions options;
  EXPECT_TRUE(options.Validate().ok());
  options.wildfire_threshold = -1;
  EXPECT_THAT(std::string(options.Validate().message()), HasSubstr("wildfire_threshold"));
  options = {};
  options.relinearize_skip = 0;
  EXPECT_THAT(std::string(options.Validate().message()), HasSubstr("relinearize_skip"));
  options = {};
  options.relinearize_rotation = std::nan("");
  EXPECT_FALSE(IncrementalSmoother::Create(Pose2{}, options).ok());
}

}  // namespace
}  // namespace loopmap
