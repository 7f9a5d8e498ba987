#include "core/graph/path_variance.h"

#include "gtest/gtest.h"

namespace loopmap {
namespace {

PoseGraph Chain(int n, double edge_variance) {
  PoseGraph graph;
  for (int i = 0; i < n; ++i) graph.nodes.push_back({NodeId(i), {double(i), 0, 0}, 99.0});
  for (int i = 1; i < n; ++i) {
    graph.edges.push_back({NodeId(i - 1),
                           NodeId(i),
                           EdgeKind::kOdometry,
                           {1, 0, 0},
                           edge_variance,
                           0.05,
                           std::nullopt});
  }
  return graph;
}

TEST(PathVarianceTest, ChainMatchesThePapersNodeModel) {
  PoseGraph graph = Chain(10, 0.06);
  AssignPathVariances(graph);
  for (int i = 0; i < 10; ++i) EXPECT_NEAR(graph.nodes[i].variance, 0.06 * i, 1e-12);
}

TEST(PathVarianceTest, ClosureGivesTheRevisitingNodeTheRevisitedNodesVariance) {
  PoseGraph graph = Chain(40, 0.06);
  graph.edges.push_back(
      {NodeId(2), NodeId(39), EdgeKind::kLoop, {0, 0, 0}, 0.5, 0.05, std::nullopt});
  AssignPathVariances(graph);
  EXPECT_NEAR(graph.nodes[39].variance, 0.12 + 0.5, 1e-12);
  EXPECT_NEAR(graph.nodes[38].variance, 0.12 + 0.5 + 0.06, 1e-12);
  EXPECT_NEAR(graph.nodes[10].variance, 0.6, 1e-12);  // Nearer the anchor by odometry.
  EXPECT_EQ(graph.nodes[0].variance, 0.0);
}

TEST(PathVarianceTest, EveryRobotsFirstNodeIsAnAnchor) {
  PoseGraph graph = Chain(3, 0.1);
  graph.nodes.push_back({NodeId(3), {}, 5.0});  // A second robot's first node.
  graph.nodes.push_back({NodeId(4), {}, 5.0});
  graph.edges.push_back(
      {NodeId(3), NodeId(4), EdgeKind::kOdometry, {1, 0, 0}, 0.2, 0.05, std::nullopt});
  AssignPathVariances(graph);
  EXPECT_EQ(graph.nodes[3].variance, 0.0);
  EXPECT_NEAR(graph.nodes[4].variance, 0.2, 1e-12);
}

}  // namespace
}  // namespace loopmap
