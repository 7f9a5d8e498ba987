#include "client/graph_io/graph_file_keyframes.h"

#include <cmath>
#include <filesystem>

#include "gtest/gtest.h"
#include "tests/testing/real_data.h"

namespace loopmap {
namespace {

Se2GraphFile Parse(const char* text) {
  absl::StatusOr<Se2GraphFile> graph = ParseSe2Graph(text, "test.g2o");
  EXPECT_TRUE(graph.ok()) << graph.status();
  return graph.ok() ? *std::move(graph) : Se2GraphFile{};
}

TEST(GraphFileKeyframesTest, OdometryIsChainedFromTheEdgesNotTheVertices) {
  // The vertices are an optimiser's guess (node 2 at 5, 5); the robot
  // measured 1 m forward, a quarter turn, 1 m forward.
  const Se2GraphFile graph = Parse(
      "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nVERTEX_SE2 2 5 5 0\n"
      "EDGE_SE2 0 1 1 0 1.5707963267948966 100 0 0 100 0 400\n"
      "EDGE_SE2 1 2 1 0 0 25 0 0 25 0 100\n");
  absl::StatusOr<std::vector<GraphFileKeyframe>> keyframes = GraphFileKeyframes(graph);
  ASSERT_TRUE(keyframes.ok()) << keyframes.status();
  ASSERT_EQ(keyframes->size(), 3u);
  EXPECT_NEAR((*keyframes)[2].T_odom_robot.x, 1.0, 1e-12);
  EXPECT_NEAR((*keyframes)[2].T_odom_robot.y, 1.0, 1e-12);
  // The step's covariance is the inverse of its information.
  EXPECT_NEAR((*keyframes)[2].odometry_covariance[0], 1.0 / 25, 1e-12);
  EXPECT_NEAR((*keyframes)[2].odometry_covariance[8], 1.0 / 100, 1e-12);
  EXPECT_TRUE((*keyframes)[2].loops.empty());
}

TEST(GraphFileKeyframesTest, ABackwardLoopIsProposedOnTheLaterKeyframeInverted) {
  const Se2GraphFile graph = Parse(
      "EDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\nEDGE_SE2 1 2 1 0 0 1 0 0 1 0 1\n"
      "EDGE_SE2 2 3 1 0 0 1 0 0 1 0 1\n"
      // Forward: node 3 seen from node 0, 3 m ahead.
      "EDGE_SE2 0 3 3 0 0 4 0 0 4 0 9\n"
      // Backward: node 0 seen from node 2, 2 m behind; anisotropic.
      "EDGE_SE2 2 0 -2 0 0 100 0 0 1 0 1\n");
  absl::StatusOr<std::vector<GraphFileKeyframe>> keyframes = GraphFileKeyframes(graph);
  ASSERT_TRUE(keyframes.ok()) << keyframes.status();
  ASSERT_EQ((*keyframes)[3].loops.size(), 1u);
  EXPECT_EQ((*keyframes)[3].loops[0].matched, 0u);
  EXPECT_NEAR((*keyframes)[3].loops[0].T_matched_query.x, 3.0, 1e-12);
  ASSERT_EQ((*keyframes)[2].loops.size(), 1u);
  const GraphFileLoop& back = (*keyframes)[2].loops[0];
  EXPECT_EQ(back.matched, 0u);
  EXPECT_NEAR(back.T_matched_query.x, 2.0, 1e-12);
  // Pure translation: the covariance carries over unrotated (x sigma^2 0.01,
  // y sigma^2 1), and the heading's uncertainty now moves the far end
  // sideways by 2 m per radian: var(y) = 1 + 2^2 * 1.
  EXPECT_NEAR(back.covariance[0], 0.01, 1e-12);
  EXPECT_NEAR(back.covariance[4], 5.0, 1e-12);
}

TEST(GraphFileKeyframesTest, AGapInTheChainNamesTheNode) {
  const Se2GraphFile graph = Parse(
      "EDGE_SE2 10 11 1 0 0 1 0 0 1 0 1\nEDGE_SE2 12 13 1 0 0 1 0 0 1 0 1\n"
      "EDGE_SE2 11 12 1 0 0 1 0 0 1 0 1\nEDGE_SE2 20 21 1 0 0 1 0 0 1 0 1\n");
  absl::StatusOr<std::vector<GraphFileKeyframe>> keyframes = GraphFileKeyframes(graph);
  ASSERT_FALSE(keyframes.ok());
  EXPECT_EQ(keyframes.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(keyframes.status().message().find("node 20 has no odometry edge from node 13"),
            std::string::npos)
      << keyframes.status();
}

TEST(GraphFileKeyframesTest, RealDataIntelBecomesOneChainWithItsLoopsProposed) {
  const absl::StatusOr<std::filesystem::path> path =
      testing::RealDataPath("pose-graphs/se-sync/intel.g2o");
  ASSERT_TRUE(path.ok()) << path.status();
  absl::StatusOr<Se2GraphFile> graph = ReadSe2GraphFile(path->string());
  ASSERT_TRUE(graph.ok()) << graph.status();
  absl::StatusOr<std::vector<GraphFileKeyframe>> keyframes = GraphFileKeyframes(*graph);
  ASSERT_TRUE(keyframes.ok()) << keyframes.status();
  EXPECT_EQ(keyframes->size(), 1728u);
  size_t loops = 0;
  for (size_t k = 0; k < keyframes->size(); ++k) {
    for (const GraphFileLoop& loop : (*keyframes)[k].loops) {
      EXPECT_LT(loop.matched, k);
      ++loops;
    }
  }
  // 2512 edges: 1727 odometry steps, the rest loops.
  EXPECT_EQ(loops, 2512u - 1727u);
}

}  // namespace
}  // namespace loopmap
