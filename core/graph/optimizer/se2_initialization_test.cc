#include "core/graph/optimizer/se2_initialization.h"

#include "gtest/gtest.h"

namespace loopmap {
namespace {

Se2Edge MakeEdge(int from, int to, Pose2 z) {
  return {NodeId(from), NodeId(to), to == from + 1 ? EdgeKind::kOdometry : EdgeKind::kLoop, z,
          Eigen::Matrix3d::Identity()};
}

// A 5-node chain whose odometry drifts (each step claims 1.1 m), closed by a
// loop 0 -> 4 that says 4 m.
Se2Problem DriftingChain() {
  Se2Problem problem;
  problem.poses.assign(5, Pose2{});
  for (int k = 0; k < 4; ++k) problem.edges.push_back(MakeEdge(k, k + 1, {1.1, 0, 0}));
  problem.edges.push_back(MakeEdge(0, 4, {4.0, 0, 0}));
  return problem;
}

TEST(InitialSe2PosesTest, OdometryChainsTheSteps) {
  const std::vector<Pose2> poses = InitialSe2Poses(DriftingChain(), Se2Initialization::kOdometry);
  EXPECT_NEAR(poses[4].x, 4.4, 1e-12);
  EXPECT_NEAR(poses[2].x, 2.2, 1e-12);
}

TEST(InitialSe2PosesTest, SpanningTreeTakesTheShortestHopPath) {
  const std::vector<Pose2> poses =
      InitialSe2Poses(DriftingChain(), Se2Initialization::kSpanningTree);
  EXPECT_NEAR(poses[4].x, 4.0, 1e-12);        // One hop over the loop.
  EXPECT_NEAR(poses[3].x, 4.0 - 1.1, 1e-12);  // Reached backwards from 4.
  EXPECT_NEAR(poses[1].x, 1.1, 1e-12);
}

TEST(InitialSe2PosesTest, FromProblemKeepsThePoses) {
  Se2Problem problem = DriftingChain();
  problem.poses[3] = {7, 8, 0.5};
  EXPECT_EQ(InitialSe2Poses(problem, Se2Initialization::kFromProblem)[3], (Pose2{7, 8, 0.5}));
}

TEST(InitialSe2PosesTest, UnreachableNodesKeepTheirPose) {
  Se2Problem problem = DriftingChain();
  problem.poses.push_back({9, 9, 0});
  EXPECT_EQ(InitialSe2Poses(problem, Se2Initialization::kSpanningTree)[5], (Pose2{9, 9, 0}));
}

TEST(ParseSe2InitializationTest, NamesRoundTripAndUnknownIsRejected) {
  for (Se2Initialization init : {Se2Initialization::kFromProblem, Se2Initialization::kOdometry,
                                 Se2Initialization::kSpanningTree}) {
    EXPECT_EQ(*ParseSe2Initialization(Se2InitializationName(init)), init);
  }
  EXPECT_EQ(ParseSe2Initialization("chordal").status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace loopmap
