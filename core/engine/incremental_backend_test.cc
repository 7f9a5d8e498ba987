#include "core/engine/incremental_backend.h"

#include <cmath>
#include <vector>

#include "core/graph/optimizer/robust_se2_solver.h"
#include "core/graph/optimizer/robust_test_graph.h"
#include "core/graph/optimizer/se2_optimizer.h"
#include "core/graph/optimizer/se2_problem.h"
#include "core/graph/optimizer/testing/batch_optimum.h"
#include "gtest/gtest.h"

namespace loopmap {
namespace {

GraphEdge ToGraphEdge(const Se2Edge& e) {
  GraphEdge g;
  g.from = e.from;
  g.to = e.to;
  g.kind = e.kind;
  g.T_from_to = e.T_from_to;
  g.variance = 1.0 / std::sqrt(e.information(0, 0));
  g.theta_sigma = 1.0 / std::sqrt(e.information(2, 2));
  return g;
}

// Drives the backend as the engine does: a node without a loop is placed by
// odometry and only appended; a node with one is solved for and every pose
// that moved by more than 1e-9 is written back.
class EngineLikeStream {
 public:
  explicit EngineLikeStream(const RobustTestGraph& g) : g_(g) {
    graph_.nodes.push_back({NodeId(0), g.truth[0], 0.0});
    arriving_.resize(g.truth.size());
    for (const Se2Edge& e : g.problem.edges) {
      arriving_[static_cast<size_t>(std::max(e.from.value(), e.to.value()))].push_back(e);
    }
  }

  // Adds nodes up to `last` (inclusive); false on a failed solve.
  bool Run(IncrementalBackend& backend, size_t last) {
    for (size_t k = graph_.nodes.size(); k <= last; ++k) {
      std::vector<GraphEdge> edges;
      Pose2 guess;
      bool loop = false;
      for (const Se2Edge& e : arriving_[k]) {
        edges.push_back(ToGraphEdge(e));
        if (e.kind == EdgeKind::kOdometry)
          guess = Compose(graph_.nodes[k - 1].T_world_node, e.T_from_to);
        loop = loop || e.kind == EdgeKind::kLoop;
      }
      if (loop || (resume && backend.Unsettled(graph_, epoch))) {
        resumed += loop ? 0 : 1;
        absl::StatusOr<IncrementalSolve> solve = backend.Solve(graph_, epoch, guess, edges);
        if (!solve.ok()) {
          ADD_FAILURE() << "node " << k << ": " << solve.status();
          return false;
        }
        last_solve = *solve;
        for (size_t n = 0; n < graph_.nodes.size(); ++n) {
          const Pose2& p = solve->poses[n];
          Pose2& mine = graph_.nodes[n].T_world_node;
          if (std::hypot(p.x - mine.x, p.y - mine.y) > 1e-9 ||
              std::abs(WrapAngle(p.theta - mine.theta)) > 1e-9) {
            mine = p;
          }
        }
        guess = solve->poses.back();
      }
      graph_.nodes.push_back({NodeId(static_cast<int64_t>(k)), guess, 0.0});
      for (const GraphEdge& e : edges) graph_.edges.push_back(e);
    }
    return true;
  }

  PoseGraph& graph() { return graph_; }
  uint64_t epoch = 0;
  // Solve a node without a loop too while the backend is Unsettled, as the
  // engine does (keyframe_processor.cc), counting those in `resumed`.
  bool resume = false;
  int resumed = 0;
  IncrementalSolve last_solve;

 private:
  const RobustTestGraph& g_;
  PoseGraph graph_;
  std::vector<std::vector<Se2Edge>> arriving_;
};

using testing::BatchOptimum;

std::vector<Pose2> Poses(const PoseGraph& graph) {
  std::vector<Pose2> poses;
  for (const GraphNode& node : graph.nodes) poses.push_back(node.T_world_node);
  return poses;
}

TEST(IncrementalBackendTest, StreamKeepsOneSmootherAndEndsNearTheBatchOptimum) {
  const RobustTestGraph g = MakeTwoLapSquare();
  EngineLikeStream stream(g);
  IncrementalBackend backend;
  ASSERT_TRUE(stream.Run(backend, g.truth.size() - 1));
  // 40 closures, one smoother: every solve after the first extended it.
  EXPECT_EQ(backend.rebuilds(), 1);
  const std::vector<Pose2> optimum = BatchOptimum(stream.graph());
  // The streamed estimate is within millimetres of the optimum, where
  // odometry alone is centimetres off.
  std::vector<Pose2> odometry = {stream.graph().nodes[0].T_world_node};
  for (const GraphEdge& e : stream.graph().edges) {
    if (e.kind == EdgeKind::kOdometry) odometry.push_back(Compose(odometry.back(), e.T_from_to));
  }
  EXPECT_GT(PositionRmse(odometry, optimum), 10 * 2e-3);
  EXPECT_LT(PositionRmse(Poses(stream.graph()), optimum), 2e-3);
  const Se2Problem problem = Se2ProblemFromPoseGraph(stream.graph());
  EXPECT_LT(Se2Chi2(problem, Poses(stream.graph())), 1.05 * Se2Chi2(problem, optimum));
}

TEST(IncrementalBackendTest, RebuildsWhenTheGraphIsNotTheOneItMirrors) {
  const RobustTestGraph g = MakeTwoLapSquare();
  EngineLikeStream stream(g);
  IncrementalBackend backend;
  ASSERT_TRUE(stream.Run(backend, 50));
  ASSERT_EQ(backend.rebuilds(), 1);

  // A rewind (another epoch) rebuilds, even though the graph only grew.
  stream.epoch = 1;
  ASSERT_TRUE(stream.Run(backend, 51));
  EXPECT_EQ(backend.rebuilds(), 2);
  EXPECT_TRUE(stream.last_solve.rebuilt);
  ASSERT_TRUE(stream.Run(backend, 54));
  EXPECT_EQ(backend.rebuilds(), 2);
  EXPECT_FALSE(stream.last_solve.rebuilt);

  // A pose the backend did not compute rebuilds.
  stream.graph().nodes[10].T_world_node.x += 0.01;
  ASSERT_TRUE(stream.Run(backend, 56));
  EXPECT_EQ(backend.rebuilds(), 3);

  // So does an edit the caller says it will not apply (a quarantine)...
  backend.Invalidate();
  ASSERT_TRUE(stream.Run(backend, 58));
  EXPECT_EQ(backend.rebuilds(), 4);
  // ... and one it silently dropped: the smoother holds more edges.
  stream.graph().edges.pop_back();
  stream.graph().edges.pop_back();
  stream.graph().nodes.pop_back();
  ASSERT_TRUE(stream.Run(backend, 60));
  EXPECT_EQ(backend.rebuilds(), 5);

  // After all that the estimate is still the graph's.
  ASSERT_TRUE(stream.Run(backend, g.truth.size() - 1));
  EXPECT_LT(PositionRmse(Poses(stream.graph()), BatchOptimum(stream.graph())), 2e-3);

  // A copy is cold: its first solve rebuilds, where the original extends.
  IncrementalBackend copy = backend;
  PoseGraph& graph = stream.graph();
  GraphEdge odometry;
  odometry.from = NodeId(static_cast<int64_t>(graph.nodes.size()) - 1);
  odometry.to = NodeId(static_cast<int64_t>(graph.nodes.size()));
  odometry.T_from_to = {1.0, 0.0, 0.0};
  odometry.variance = 0.1;
  const Pose2 next = Compose(graph.nodes.back().T_world_node, odometry.T_from_to);
  const absl::StatusOr<IncrementalSolve> cold = copy.Solve(graph, stream.epoch, next, {odometry});
  ASSERT_TRUE(cold.ok()) << cold.status();
  EXPECT_TRUE(cold->rebuilt);
  const absl::StatusOr<IncrementalSolve> warm =
      backend.Solve(graph, stream.epoch, next, {odometry});
  ASSERT_TRUE(warm.ok()) << warm.status();
  EXPECT_FALSE(warm->rebuilt);
}

TEST(IncrementalBackendTest, SettlingCutShortIsResumedUntilNothingIsLeft) {
  // One lap closure (60 -> 20) on odometry turning 0.01 rad per step too far:
  // the correction moves most of the graph by metres.
  RobustTestGraph g = MakeTwoLapSquare();
  for (Se2Edge& e : g.problem.edges) {
    if (IsOdometryEdge(e)) e.T_from_to.theta = WrapAngle(e.T_from_to.theta + 0.01);
  }
  std::erase_if(g.problem.edges,
                [](const Se2Edge& e) { return !IsOdometryEdge(e) && e.from.value() != 60; });
  IncrementalBackendOptions options;
  options.max_settle_updates = 1;
  double rmse[2] = {0.0, 0.0};  // Without, with resume_settling.
  for (const bool resume : {true, false}) {
    SCOPED_TRACE(resume ? "resume" : "no resume");
    options.resume_settling = resume;
    IncrementalBackend backend(options);
    EngineLikeStream stream(g);
    stream.resume = true;
    ASSERT_TRUE(stream.Run(backend, 60));
    EXPECT_TRUE(stream.last_solve.unsettled);
    EXPECT_EQ(backend.Unsettled(stream.graph(), stream.epoch), resume);
    EXPECT_FALSE(backend.Unsettled(stream.graph(), stream.epoch + 1));  // Not its graph.
    ASSERT_TRUE(stream.Run(backend, g.truth.size() - 1));
    rmse[resume] = PositionRmse(Poses(stream.graph()), BatchOptimum(stream.graph()));
    if (resume) {
      // Each node after the closure paid for a step until one found nothing.
      EXPECT_GT(stream.resumed, 0);
      EXPECT_LT(stream.resumed, 20);
      EXPECT_FALSE(stream.last_solve.unsettled);
      EXPECT_FALSE(backend.Unsettled(stream.graph(), stream.epoch));
    } else {
      EXPECT_EQ(stream.resumed, 0);
    }
  }
  // Resumed, the map ends at its graph's optimum; left, millimetres off.
  EXPECT_GT(rmse[0], 1e-3);
  EXPECT_LT(rmse[1], rmse[0] / 10);
}

TEST(IncrementalBackendTest, SecondRobotsFirstNodeIsFixedLikeTheBatchBackend) {
  const RobustTestGraph g = MakeTwoLapSquare();
  EngineLikeStream stream(g);
  IncrementalBackend backend;
  ASSERT_TRUE(stream.Run(backend, 45));
  PoseGraph& graph = stream.graph();
  // Robot B starts at node 3's true place (its first node has no odometry
  // edge) and drives two metres along the first side; its third node sees
  // robot A's node 5.
  const Pose2 start = g.truth[3];
  const int64_t b0 = static_cast<int64_t>(graph.nodes.size());
  graph.nodes.push_back({NodeId(b0), start, 0.0});
  GraphEdge odometry;
  odometry.kind = EdgeKind::kOdometry;
  odometry.T_from_to = {1.02, 0.0, 0.01};
  odometry.variance = 0.1;
  odometry.theta_sigma = 0.03;
  odometry.from = NodeId(b0);
  odometry.to = NodeId(b0 + 1);
  graph.nodes.push_back({NodeId(b0 + 1), Compose(start, odometry.T_from_to), 0.0});
  graph.edges.push_back(odometry);
  odometry.from = NodeId(b0 + 1);
  odometry.to = NodeId(b0 + 2);
  GraphEdge loop;
  loop.kind = EdgeKind::kLoop;
  loop.from = NodeId(5);
  loop.to = NodeId(b0 + 2);
  loop.variance = 0.05;
  loop.theta_sigma = 0.02;
  absl::StatusOr<IncrementalSolve> solve =
      backend.Solve(graph, stream.epoch,
                    Compose(graph.nodes.back().T_world_node, odometry.T_from_to), {odometry, loop});
  ASSERT_TRUE(solve.ok()) << solve.status();
  EXPECT_EQ(solve->poses[static_cast<size_t>(b0)], start);  // Held bit for bit.
  graph.nodes.push_back({NodeId(b0 + 2), solve->poses.back(), 0.0});
  graph.edges.push_back(odometry);
  graph.edges.push_back(loop);
  const std::vector<Pose2> optimum = BatchOptimum(graph, {NodeId(0), NodeId(b0)});
  EXPECT_LT(PositionRmse(solve->poses, optimum), 2e-3);
  // The loop pulled robot B's last node 4 cm onto node 5.
  EXPECT_LT(Distance(solve->poses.back(), solve->poses[5]), 0.02);
}

TEST(IncrementalBackendTest, BadEdgeIsRefusedAndTheNextSolveRebuilds) {
  const RobustTestGraph g = MakeTwoLapSquare();
  EngineLikeStream stream(g);
  IncrementalBackend backend;
  ASSERT_TRUE(stream.Run(backend, 45));
  GraphEdge bad;
  bad.kind = EdgeKind::kLoop;
  bad.from = NodeId(3);
  bad.to = NodeId(99);  // No such node.
  const absl::StatusOr<IncrementalSolve> solve =
      backend.Solve(stream.graph(), stream.epoch, Pose2{}, {bad});
  ASSERT_FALSE(solve.ok());
  EXPECT_EQ(solve.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(solve.status().message().find("99"), std::string::npos) << solve.status();
  ASSERT_TRUE(stream.Run(backend, 47));
  EXPECT_EQ(backend.rebuilds(), 2);
}

}  // namespace
}  // namespace loopmap
