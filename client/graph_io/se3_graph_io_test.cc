#include "client/graph_io/se3_graph_io.h"

#include <filesystem>

#include "core/graph/optimizer/se3_optimizer.h"
#include "gtest/gtest.h"
#include "tests/testing/real_data.h"

namespace loopmap {
namespace {

constexpr char kInfo[] = " 10 0 0 0 0 0 10 0 0 0 0 10 0 0 0 400 1 2 399 0.5 99";

std::string Graph() {
  return std::string("VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\n") +
         "VERTEX_SE3:QUAT 1 1 0 0 0 0 0.7071067811865476 0.7071067811865476\n" +
         "EDGE_SE3:QUAT 0 1 1 0 0 0 0 0.7071067811865476 0.7071067811865476" + kInfo + "\n";
}

TEST(ParseSe3GraphTest, ReadsVerticesEdgesAndUpperTriangularInformation) {
  absl::StatusOr<Se3GraphFile> g = ParseSe3Graph(Graph(), "inline.g2o");
  ASSERT_TRUE(g.ok()) << g.status();
  EXPECT_TRUE(g->has_vertices);
  ASSERT_EQ(g->problem.edges.size(), 1u);
  const auto& I = g->problem.edges[0].information;
  EXPECT_EQ(I(0, 0), 10);
  EXPECT_EQ(I(3, 3), 400);
  EXPECT_EQ(I(3, 4), 1);
  EXPECT_EQ(I(5, 3), 2);
  EXPECT_EQ(I(4, 4), 399);
  EXPECT_EQ(I(4, 5), 0.5);
  EXPECT_EQ(I(5, 5), 99);
  EXPECT_NEAR(Se3Chi2(g->problem, g->problem.poses), 0.0, 1e-20);
}

TEST(ParseSe3GraphTest, EdgesOnlyFileIsChainedAndErrorsNameTheLine) {
  absl::StatusOr<Se3GraphFile> g = ParseSe3Graph(
      std::string("EDGE_SE3:QUAT 0 1 1 0 0 0 0 0.7071067811865476 0.7071067811865476") + kInfo +
          "\nEDGE_SE3:QUAT 1 2 1 0 0 0 0 0 1" + kInfo + "\n",
      "edges.g2o");
  ASSERT_TRUE(g.ok()) << g.status();
  EXPECT_FALSE(g->has_vertices);
  EXPECT_NEAR(g->problem.poses[2].t.x(), 1.0, 1e-12);  // Turned left, then 1 m along +y.
  EXPECT_NEAR(g->problem.poses[2].t.y(), 1.0, 1e-12);

  g = ParseSe3Graph("VERTEX_SE3:QUAT 0 0 0 0 0 0 0\n", "short.g2o");
  ASSERT_FALSE(g.ok());
  EXPECT_NE(g.status().message().find("short.g2o:1:"), std::string::npos) << g.status();
}

TEST(WriteSe3GraphTest, RoundTripsExactly) {
  absl::StatusOr<Se3GraphFile> g = ParseSe3Graph(Graph(), "inline.g2o");
  ASSERT_TRUE(g.ok());
  absl::StatusOr<Se3GraphFile> back = ParseSe3Graph(WriteSe3Graph(*g, g->problem.poses), "w");
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->problem.edges[0].information, g->problem.edges[0].information);
  EXPECT_TRUE(back->problem.poses[1].t.isApprox(g->problem.poses[1].t));
  EXPECT_NEAR(back->problem.poses[1].q.angularDistance(g->problem.poses[1].q), 0.0, 1e-12);
}

TEST(OptimizeSe3Test, PerturbedLoopReturnsToZeroChi2) {
  // Square of four 1 m steps with left turns, consistent; perturb the guess.
  const Eigen::Quaterniond left(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  Se3Problem problem;
  for (int k = 0; k < 4; ++k) {
    problem.edges.push_back({NodeId(k),
                             NodeId((k + 1) % 4),
                             EdgeKind::kOdometry,
                             {Eigen::Vector3d(1, 0, 0), left},
                             Eigen::Matrix<double, 6, 6>::Identity()});
  }
  problem.poses.assign(4, Pose3{});
  problem.poses[1].t = {1.2, 0.1, 0.3};
  problem.poses[2].t = {0.8, 1.1, -0.2};
  problem.poses[3].t = {0.1, 0.9, 0.1};
  Se3OptimizerOptions options;
  options.initialize_from_problem = true;
  absl::StatusOr<Se3OptimizerResult> result = OptimizeSe3(problem, options);
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_GT(result->summary.initial_chi2, 0.1);
  EXPECT_LT(result->summary.final_chi2, 1e-12);
  EXPECT_NEAR(result->poses[2].t.x(), 1.0, 1e-6);
  EXPECT_NEAR(result->poses[2].t.y(), 1.0, 1e-6);
}

TEST(ReadSe3GraphFileTest, Sphere2500IsReadAndOptimised) {
  const absl::StatusOr<std::filesystem::path> path =
      testing::RealDataPath("pose-graphs/se-sync/sphere2500.g2o");
  ASSERT_TRUE(path.ok()) << path.status();
  absl::StatusOr<Se3GraphFile> g = ReadSe3GraphFile(path->string());
  ASSERT_TRUE(g.ok()) << g.status();
  EXPECT_EQ(g->problem.num_nodes(), 2500);
  EXPECT_EQ(g->problem.edges.size(), 4949u);
  absl::StatusOr<Se3OptimizerResult> result = OptimizeSe3(g->problem);
  ASSERT_TRUE(result.ok());
  EXPECT_LT(result->summary.final_chi2, result->summary.initial_chi2);
  std::printf("sphere2500: chi2 %.6f -> %.6f, %d iterations, %.1f ms\n",
              result->summary.initial_chi2, result->summary.final_chi2, result->summary.iterations,
              result->summary.solve_seconds * 1e3);
}

}  // namespace
}  // namespace loopmap
