#include "core/graph/relaxation.h"

#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include "core/graph/pose_graph_validation.h"
#include "core/graph/variance_model.h"
#include "core/types.h"
#include "gtest/gtest.h"

namespace loopmap {
namespace {

constexpr double kPi = std::numbers::pi;

// Ground truth of a square walk: `side` metres per side, one node per metre,
// turning left by 90 degrees at each corner. Node k heads along its side.
std::vector<Pose2> SquareTruth(int side) {
  std::vector<Pose2> truth;
  Pose2 corner;
  for (int s = 0; s < 4; ++s) {
    const double heading = WrapAngle(s * kPi / 2);
    for (int k = 0; k < side; ++k) {
      truth.push_back(
          {corner.x + k * std::cos(heading), corner.y + k * std::sin(heading), heading});
    }
    corner = {corner.x + side * std::cos(heading), corner.y + side * std::sin(heading), 0.0};
  }
  return truth;
}

// A graph dead-reckoned from odometry whose rotations are biased by
// `heading_bias` rad per step, plus one exact loop-closure edge last -> 0.
PoseGraph BiasedLoop(const std::vector<Pose2>& truth, double heading_bias) {
  const VarianceModelOptions model;
  PoseGraph graph;
  GraphNode first;
  first.id = NodeId(0);
  first.variance = kFirstNodeVariance;
  graph.nodes.push_back(first);
  for (size_t i = 0; i + 1 < truth.size(); ++i) {
    Pose2 measured = Between(truth[i], truth[i + 1]);
    measured.theta = WrapAngle(measured.theta + heading_bias);
    const double length = std::hypot(measured.x, measured.y);
    GraphEdge edge;
    edge.from = NodeId(i);
    edge.to = NodeId(i + 1);
    edge.T_from_to = measured;
    edge.variance = OdometryEdgeVariance(length, model);
    graph.edges.push_back(edge);
    GraphNode next;
    next.id = NodeId(i + 1);
    next.T_world_node = Compose(graph.nodes[i].T_world_node, measured);
    next.variance = NextNodeVariance(graph.nodes[i].variance, length, model);
    graph.nodes.push_back(next);
  }
  GraphEdge closure;
  closure.from = NodeId(truth.size() - 1);
  closure.to = NodeId(0);
  closure.kind = EdgeKind::kLoop;
  closure.T_from_to = Between(truth.back(), truth.front());
  closure.variance = 0.05;
  closure.theta_sigma = 0.01;
  graph.edges.push_back(closure);
  return graph;
}

// Position disagreement of the loop-closure edge (the last edge).
double ClosingError(const PoseGraph& graph) {
  const GraphEdge& closure = graph.edges.back();
  const Pose2 predicted =
      Compose(graph.nodes[closure.from.value()].T_world_node, closure.T_from_to);
  return Distance(predicted, graph.nodes[closure.to.value()].T_world_node);
}

double MaxErrorToTruth(const PoseGraph& graph, const std::vector<Pose2>& truth) {
  double worst = 0.0;
  for (size_t i = 0; i < truth.size(); ++i) {
    worst = std::max(worst, Distance(graph.nodes[i].T_world_node, truth[i]));
  }
  return worst;
}

double MaxDifference(const PoseGraph& a, const PoseGraph& b) {
  double worst = 0.0;
  for (size_t i = 0; i < a.nodes.size(); ++i) {
    worst = std::max(worst, Distance(a.nodes[i].T_world_node, b.nodes[i].T_world_node));
  }
  return worst;
}

GraphEdge Edge(int from, int to, Pose2 T_from_to, double variance, double theta_sigma = 0.05) {
  GraphEdge edge;
  edge.from = NodeId(from);
  edge.to = NodeId(to);
  edge.T_from_to = T_from_to;
  edge.variance = variance;
  edge.theta_sigma = theta_sigma;
  return edge;
}

GraphNode Node(int id, Pose2 pose, double variance) {
  GraphNode node;
  node.id = NodeId(id);
  node.T_world_node = pose;
  node.variance = variance;
  return node;
}

TEST(RelaxationTest, SquareLoopClosureRemovesMostOfTheDrift) {
  const std::vector<Pose2> truth = SquareTruth(4);  // 16 nodes, 4 x 4 m.
  PoseGraph graph = BiasedLoop(truth, /*heading_bias=*/0.03);
  ASSERT_TRUE(ValidatePoseGraph(graph).ok());
  const double closing_before = ClosingError(graph);
  const double truth_before = MaxErrorToTruth(graph, truth);

  const RelaxationSummary summary = Relax(graph, RelaxationOptions{});
  const double closing_after = ClosingError(graph);
  const double truth_after = MaxErrorToTruth(graph, truth);
  std::printf(
      "square 4x4 m, 0.03 rad/step bias, 20 sweeps: closing %.3f -> %.3f m, "
      "max error to truth %.3f -> %.3f m, max correction %.3f m, residual %.2e m\n",
      closing_before, closing_after, truth_before, truth_after, summary.max_correction_m,
      summary.final_max_step_m);
  EXPECT_EQ(summary.iterations, 20);
  EXPECT_GT(closing_before, 0.8);
  EXPECT_LT(closing_after, 0.25 * closing_before);
  // The biased odometry disagrees with the truth, so the optimum is not the
  // truth; 0.35 m on a 16 m loop with 0.48 rad of accumulated heading error.
  EXPECT_LT(truth_after, 0.5 * truth_before);

  // Run to convergence: the biased odometry disagrees with the truth, so the
  // optimum is not the truth, but it is within 0.2 m of it on this 16 m loop
  // with 0.45 rad of accumulated heading error (measured: 0.148 m).
  PoseGraph converged = BiasedLoop(truth, 0.03);
  RelaxationOptions many;
  many.iterations = 300;
  const RelaxationSummary converged_summary = Relax(converged, many);
  std::printf("  after %d sweeps: max error to truth %.3f m, closing %.3f m, residual %.2e m\n",
              many.iterations, MaxErrorToTruth(converged, truth), ClosingError(converged),
              converged_summary.final_max_step_m);
  EXPECT_LT(MaxErrorToTruth(converged, truth), 0.2);
  EXPECT_LT(converged_summary.final_max_step_m, 1e-6);
  EXPECT_GT(summary.max_correction_m, 0.3);
  EXPECT_GT(summary.mean_correction_m, 0.0);
  EXPECT_LE(summary.mean_correction_m, summary.max_correction_m);
}

TEST(RelaxationTest, AnchorNeverMoves) {
  PoseGraph graph = BiasedLoop(SquareTruth(4), 0.03);
  // Even an anchor away from the origin with a conflicting edge keeps its pose.
  graph.nodes[0].T_world_node = {0.3, -0.2, 0.1};
  const GraphNode anchor = graph.nodes[0];
  RelaxationOptions options;
  options.iterations = 50;
  Relax(graph, options);
  EXPECT_EQ(graph.nodes[0].T_world_node, anchor.T_world_node);
  EXPECT_EQ(graph.nodes[0].variance, anchor.variance);
}

// x-only graph, fixed orientation: 0 -(1 m, v 0.1)-> 1 -(1 m, v 0.1)-> 2 and a
// conflicting 0 -(2.3 m, v 0.2)-> 2.
PoseGraph ConflictingLine() {
  PoseGraph graph;
  graph.nodes = {Node(0, {0, 0, 0}, 0.0), Node(1, {1, 0, 0}, 0.1), Node(2, {2, 0, 0}, 0.2)};
  graph.edges = {Edge(0, 1, {1, 0, 0}, 0.1), Edge(1, 2, {1, 0, 0}, 0.1),
                 Edge(0, 2, {2.3, 0, 0}, 0.2)};
  return graph;
}

TEST(RelaxationTest, OneSweepMatchesHandComputation) {
  PoseGraph graph = ConflictingLine();
  RelaxationOptions options;
  options.iterations = 1;
  options.relax_orientation = false;
  Relax(graph, options);
  // Node 1: estimates 0+1 (w 1/0.1 = 10) and 2-1 (w 1/(0.2+0.1) = 10/3):
  //   x1 = 1, v1 = 2 / (10 + 10/3) = 0.15.
  // Node 2: estimates x1+1 = 2 (w 1/(0.15+0.1) = 4) and 2.3 (w 1/0.2 = 5):
  //   x2 = (8 + 11.5) / 9 = 2.1666..., v2 = 2 / 9.
  EXPECT_NEAR(graph.nodes[1].T_world_node.x, 1.0, 1e-12);
  EXPECT_NEAR(graph.nodes[1].variance, 0.15, 1e-12);
  EXPECT_NEAR(graph.nodes[2].T_world_node.x, 19.5 / 9.0, 1e-12);
  EXPECT_NEAR(graph.nodes[2].variance, 2.0 / 9.0, 1e-12);
  EXPECT_EQ(graph.nodes[1].T_world_node.y, 0.0);
  EXPECT_EQ(graph.nodes[2].T_world_node.theta, 0.0);
}

TEST(RelaxationTest, ConvergesToHandComputedFixedPoint) {
  // Fixed point of the update rules, solved independently: first the two
  // variance equations (a contraction), then the 2x2 linear system for x1, x2.
  double v1 = 0.1, v2 = 0.2;
  for (int i = 0; i < 500; ++i) {
    v1 = 2.0 / (1.0 / 0.1 + 1.0 / (v2 + 0.1));
    v2 = 2.0 / (1.0 / (v1 + 0.1) + 1.0 / 0.2);
  }
  // x1 (10 + b) - b x2 = 10 - b,  with b = 1/(v2+0.1)
  // x2 (a + 5) - a x1 = a + 11.5, with a = 1/(v1+0.1)
  const double a = 1.0 / (v1 + 0.1), b = 1.0 / (v2 + 0.1);
  const double m11 = 10 + b, m12 = -b, r1 = 10 - b;
  const double m21 = -a, m22 = a + 5, r2 = a + 11.5;
  const double det = m11 * m22 - m12 * m21;
  const double x1 = (r1 * m22 - m12 * r2) / det;
  const double x2 = (m11 * r2 - m21 * r1) / det;

  PoseGraph graph = ConflictingLine();
  RelaxationOptions options;
  options.iterations = 200;
  options.relax_orientation = false;
  const RelaxationSummary summary = Relax(graph, options);
  std::printf("conflicting line fixed point: x1 %.9f x2 %.9f v1 %.9f v2 %.9f\n", x1, x2, v1, v2);
  EXPECT_NEAR(graph.nodes[1].T_world_node.x, x1, 1e-6);
  EXPECT_NEAR(graph.nodes[2].T_world_node.x, x2, 1e-6);
  EXPECT_NEAR(graph.nodes[1].variance, v1, 1e-6);
  EXPECT_NEAR(graph.nodes[2].variance, v2, 1e-6);
  EXPECT_LT(summary.final_max_step_m, 1e-9);
  // The conflict is shared: both nodes are pushed beyond their odometry.
  EXPECT_GT(x1, 1.0);
  EXPECT_GT(x2, 2.0);
  EXPECT_LT(x2, 2.3);
}

TEST(RelaxationTest, HeadingsAveragedAcrossThePiSeamAndWrapped) {
  // Two parallel edges 0 -> 1 measuring +0.01 and -0.01 rad from an anchor
  // heading pi: estimates -pi+0.01 and pi-0.01 must average to pi, not 0.
  PoseGraph graph;
  graph.nodes = {Node(0, {0, 0, kPi}, 0.0), Node(1, {-1, 0, kPi}, 0.06)};
  graph.edges = {Edge(0, 1, {1, 0, 0.01}, 0.06), Edge(0, 1, {1, 0, -0.01}, 0.06)};
  const RelaxationSummary summary = Relax(graph, RelaxationOptions{});
  const double theta = graph.nodes[1].T_world_node.theta;
  EXPECT_NEAR(std::abs(WrapAngle(theta - kPi)), 0.0, 1e-9);
  EXPECT_GT(theta, -kPi);
  EXPECT_LE(theta, kPi);
  EXPECT_NEAR(graph.nodes[1].T_world_node.x, -1.0, 1e-3);
  EXPECT_LT(summary.max_heading_correction_rad, 1e-9);

  PoseGraph square = BiasedLoop(SquareTruth(4), 0.2);  // Large drift, headings wrap.
  Relax(square, RelaxationOptions{});
  for (const GraphNode& node : square.nodes) {
    EXPECT_GT(node.T_world_node.theta, -kPi) << "node " << node.id;
    EXPECT_LE(node.T_world_node.theta, kPi) << "node " << node.id;
  }
}

TEST(RelaxationTest, OdometryOnlyGraphKeepsItsPoses) {
  // A winding chain, dead-reckoned exactly from its own edges: nothing to fix.
  std::vector<Pose2> truth = SquareTruth(3);
  PoseGraph graph = BiasedLoop(truth, 0.07);
  graph.edges.pop_back();  // Drop the loop closure.
  const PoseGraph before = graph;
  const RelaxationSummary summary = Relax(graph, RelaxationOptions{});
  EXPECT_LT(MaxDifference(graph, before), 1e-12);
  for (size_t i = 0; i < graph.nodes.size(); ++i) {
    EXPECT_NEAR(WrapAngle(graph.nodes[i].T_world_node.theta - before.nodes[i].T_world_node.theta),
                0.0, 1e-12);
  }
  EXPECT_LT(summary.max_correction_m, 1e-12);
  EXPECT_LT(summary.final_max_step_m, 1e-12);
}

TEST(RelaxationTest, VarianceNeverDropsBelowFloorExceptAnchor) {
  PoseGraph graph;
  graph.nodes = {Node(0, {0, 0, 0}, 0.0), Node(1, {1, 0, 0}, 0.0), Node(2, {2, 0, 0}, 0.0)};
  graph.edges = {Edge(0, 1, {1, 0, 0}, 0.0, 0.0), Edge(1, 2, {1, 0, 0}, 0.0, 0.0),
                 Edge(0, 2, {2.5, 0, 0}, 0.0, 0.0)};
  RelaxationOptions options;
  options.min_variance = 0.01;
  Relax(graph, options);
  EXPECT_EQ(graph.nodes[0].variance, 0.0);
  for (size_t i = 1; i < graph.nodes.size(); ++i) {
    EXPECT_GE(graph.nodes[i].variance, options.min_variance) << "node " << i;
    EXPECT_TRUE(std::isfinite(graph.nodes[i].T_world_node.x)) << "node " << i;
  }
}

TEST(RelaxationTest, TwentySweepsLeaveAResidualOnALongLoop) {
  // 10 x 10 m square, 40 nodes: Gauss-Seidel needs O(loop length) sweeps.
  const std::vector<Pose2> truth = SquareTruth(10);
  const PoseGraph initial = BiasedLoop(truth, 0.01);
  PoseGraph twenty = initial;
  const RelaxationSummary summary20 = Relax(twenty, RelaxationOptions{});
  PoseGraph converged = initial;
  RelaxationOptions many;
  many.iterations = 3000;
  const RelaxationSummary summary_many = Relax(converged, many);

  const double closing_before = ClosingError(initial);
  const double closing_20 = ClosingError(twenty);
  const double closing_many = ClosingError(converged);
  const double gap_20 = MaxDifference(twenty, converged);
  std::printf(
      "square 10x10 m (40 nodes), 0.01 rad/step bias: closing error %.3f m -> %.3f m "
      "after 20 sweeps (residual step %.2e m, %.3f m from the converged graph) -> "
      "%.3f m after %d sweeps (residual %.2e m); max error to truth %.3f / %.3f / %.3f m\n",
      closing_before, closing_20, summary20.final_max_step_m, gap_20, closing_many,
      summary_many.iterations, summary_many.final_max_step_m, MaxErrorToTruth(initial, truth),
      MaxErrorToTruth(twenty, truth), MaxErrorToTruth(converged, truth));
  EXPECT_LT(closing_20, 0.5 * closing_before);  // 20 sweeps reduce the error...
  EXPECT_GT(gap_20, 0.01);                      // ...but have not converged,
  EXPECT_GT(summary20.final_max_step_m, 10 * summary_many.final_max_step_m);
  EXPECT_LT(MaxErrorToTruth(converged, truth), MaxErrorToTruth(twenty, truth));
}

TEST(RelaxationTest, EarlyStopWhenConverged) {
  PoseGraph graph = ConflictingLine();
  RelaxationOptions options;
  options.iterations = 1000;
  options.relax_orientation = false;
  options.convergence_tolerance_m = 1e-9;
  options.convergence_tolerance_rad = 1e-9;
  const RelaxationSummary summary = Relax(graph, options);
  EXPECT_LT(summary.iterations, 1000);
  EXPECT_LE(summary.final_max_step_m, 1e-9);
}

TEST(RelaxationTest, InvalidEdgesAreIgnoredAndCounted) {
  PoseGraph graph = ConflictingLine();
  graph.edges.push_back(Edge(1, 7, {1, 0, 0}, 0.1));  // Missing node.
  graph.edges.push_back(Edge(2, 2, {0, 0, 0}, 0.1));  // Self-loop.
  EXPECT_FALSE(ValidatePoseGraph(graph).ok());
  const RelaxationSummary summary = Relax(graph, RelaxationOptions{});
  EXPECT_EQ(summary.ignored_edges, 2);
  EXPECT_TRUE(std::isfinite(graph.nodes[2].T_world_node.x));
}

TEST(RelaxationTest, InvalidOptionsLeaveGraphUntouched) {
  RelaxationOptions options;
  options.min_variance = 0.0;
  EXPECT_EQ(options.Validate().code(), absl::StatusCode::kInvalidArgument);
  PoseGraph graph = BiasedLoop(SquareTruth(4), 0.03);
  const PoseGraph before = graph;
  const RelaxationSummary summary = Relax(graph, options);
  EXPECT_EQ(summary.iterations, 0);
  EXPECT_EQ(MaxDifference(graph, before), 0.0);

  RelaxationOptions negative;
  negative.iterations = -1;
  EXPECT_FALSE(negative.Validate().ok());
  EXPECT_TRUE(RelaxationOptions{}.Validate().ok());
}

TEST(PoseGraphValidationTest, NamesTheOffendingElement) {
  PoseGraph graph = ConflictingLine();
  EXPECT_TRUE(ValidatePoseGraph(graph).ok());
  graph.nodes[2].id = NodeId(5);
  absl::Status status = ValidatePoseGraph(graph);
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(status.message().find("index 2"), std::string::npos) << status;
  graph = ConflictingLine();
  graph.edges[1].variance = -1.0;
  status = ValidatePoseGraph(graph);
  EXPECT_NE(status.message().find("edge 1"), std::string::npos) << status;
  graph = ConflictingLine();
  graph.nodes[1].T_world_node.x = std::nan("");
  EXPECT_FALSE(ValidatePoseGraph(graph).ok());
}

}  // namespace
}  // namespace loopmap
