#include "core/graph/optimizer/se2_problem.h"

#include <cmath>
#include <numbers>

#include "gtest/gtest.h"

namespace loopmap {
namespace {

Se2Edge MakeEdge(int from, int to, Pose2 z, Eigen::Matrix3d info = Eigen::Matrix3d::Identity()) {
  return {NodeId(from), NodeId(to), EdgeKind::kOdometry, z, info};
}

TEST(Se2EdgeErrorTest, TranslationErrorIsExpressedInTheMeasurementFrame) {
  // Z points along +y (heading pi/2); the pose sits 1 m further along world x
  // than measured. In Z's frame that surplus is along -y.
  const Se2Edge edge = MakeEdge(0, 1, {1.0, 0.0, std::numbers::pi / 2});
  const Eigen::Vector3d e = Se2EdgeError(edge, {0, 0, 0}, {2.0, 0.0, std::numbers::pi / 2});
  EXPECT_NEAR(e.x(), 0.0, 1e-12);
  EXPECT_NEAR(e.y(), -1.0, 1e-12);
  EXPECT_NEAR(e.z(), 0.0, 1e-12);
}

TEST(Se2EdgeErrorTest, AngleErrorIsWrapped) {
  const Se2Edge edge = MakeEdge(0, 1, {0.0, 0.0, 3.0});
  const Eigen::Vector3d e = Se2EdgeError(edge, {0, 0, 0}, {0.0, 0.0, -3.0});
  EXPECT_NEAR(e.z(), 2.0 * std::numbers::pi - 6.0, 1e-12);
}

TEST(Se2Chi2Test, SumsWeightedSquaredErrors) {
  Se2Problem problem;
  problem.poses = {{0, 0, 0}, {1.5, 0, 0}};
  problem.edges = {MakeEdge(0, 1, {1, 0, 0}, Eigen::Vector3d(2, 2, 2).asDiagonal()),
                   MakeEdge(0, 1, {2, 0, 0}, Eigen::Vector3d(4, 4, 4).asDiagonal())};
  EXPECT_NEAR(Se2Chi2(problem, problem.poses), 2 * 0.25 + 4 * 0.25, 1e-12);
}

TEST(Se2ProblemValidateTest, RejectsEdgeToMissingNodeNamingIt) {
  Se2Problem problem;
  problem.poses = {{0, 0, 0}};
  problem.edges = {MakeEdge(0, 3, {1, 0, 0})};
  const absl::Status status = problem.Validate();
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(status.message().find("edge 0 (0 -> 3)"), std::string::npos) << status;
}

TEST(Se2ProblemValidateTest, RejectsIndefiniteInformation) {
  Se2Problem problem;
  problem.poses = {{0, 0, 0}, {1, 0, 0}};
  problem.edges = {MakeEdge(0, 1, {1, 0, 0}, Eigen::Vector3d(1, -1, 1).asDiagonal())};
  EXPECT_EQ(problem.Validate().code(), absl::StatusCode::kInvalidArgument);
}

TEST(Se2ProblemValidateTest, AcceptsWellFormedProblem) {
  Se2Problem problem;
  problem.poses = {{0, 0, 0}, {1, 0, 0}};
  problem.edges = {MakeEdge(0, 1, {1, 0, 0})};
  EXPECT_TRUE(problem.Validate().ok());
}

TEST(Se2ProblemFromPoseGraphTest, InformationIsInverseSquaredSigmas) {
  PoseGraph graph;
  graph.nodes = {{NodeId(0), {0, 0, 0}, 0.0}, {NodeId(1), {1, 0, 0}, 0.1}};
  graph.edges = {{NodeId(0), NodeId(1), EdgeKind::kLoop, {1, 0, 0}, 0.5, 0.1, std::nullopt}};
  const Se2Problem problem = Se2ProblemFromPoseGraph(graph);
  ASSERT_EQ(problem.edges.size(), 1u);
  EXPECT_EQ(problem.edges[0].kind, EdgeKind::kLoop);
  EXPECT_NEAR(problem.edges[0].information(0, 0), 4.0, 1e-12);
  EXPECT_NEAR(problem.edges[0].information(1, 1), 4.0, 1e-12);
  EXPECT_NEAR(problem.edges[0].information(2, 2), 100.0, 1e-9);
  EXPECT_EQ(problem.edges[0].information(0, 2), 0.0);
  ASSERT_EQ(problem.fixed.size(), 1u);
  EXPECT_EQ(problem.fixed[0], NodeId(0));
  EXPECT_TRUE(problem.Validate().ok());
}

}  // namespace
}  // namespace loopmap

namespace loopmap {
namespace {

TEST(PositionRmseTest, IsTheRootMeanSquareOfThePositionDifferences) {
  const std::vector<Pose2> a = {{0, 0, 0}, {1, 0, 0.5}, {2, 0, 1.0}};
  const std::vector<Pose2> b = {{0, 0, 3}, {1, 3, 0.5}, {2, 4, 1.0}};  // Headings ignored.
  EXPECT_NEAR(PositionRmse(a, b), std::sqrt((0.0 + 9.0 + 16.0) / 3.0), 1e-12);
  EXPECT_EQ(PositionRmse(a, a), 0.0);
  EXPECT_EQ(PositionRmse({}, {}), 0.0);
}

}  // namespace
}  // namespace loopmap
