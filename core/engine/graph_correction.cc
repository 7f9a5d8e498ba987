#include "core/engine/graph_correction.h"

#include <algorithm>
#include <cmath>
#include <cstddef>

#include "absl/strings/str_format.h"
#include "core/engine/incremental_backend.h"
#include "core/graph/optimizer/se2_optimizer.h"
#include "core/graph/optimizer/se2_problem.h"
#include "core/graph/path_variance.h"
#include "core/graph/relaxation.h"

namespace loopmap::engine_internal {
namespace {

// Poses that moved by less than this are not rewritten as a new pose row.
constexpr double kPoseEpsilon = 1e-9;

// Every node no odometry edge leads into (a robot's first node) holds its
// robot's gauge.
std::vector<NodeId> Anchors(const PoseGraph& graph) {
  std::vector<bool> has_parent(graph.nodes.size(), false);
  for (const GraphEdge& edge : graph.edges) {
    if (edge.kind == EdgeKind::kOdometry) has_parent[static_cast<size_t>(edge.to.value())] = true;
  }
  std::vector<NodeId> anchors;
  for (size_t i = 0; i < has_parent.size(); ++i) {
    if (!has_parent[i]) anchors.push_back(NodeId(static_cast<int64_t>(i)));
  }
  return anchors;
}

}  // namespace

absl::StatusOr<GraphCorrection> CorrectGraph(const MapState& state, const KeyframeEdit& edit,
                                             const EngineOptions& options) {
  PoseGraph graph = state.graph();
  graph.nodes.push_back({edit.node.id, edit.node.T_world_node, edit.node.variance});
  // In EdgesOf's order, so the incremental smoother mirrors the graph the
  // edit leaves behind.
  std::vector<GraphEdge> new_edges;
  for (const GraphEdge* edge : EdgesOf(edit)) new_edges.push_back(*edge);
  graph.edges.insert(graph.edges.end(), new_edges.begin(), new_edges.end());
  // The new closures' edges come last; their residuals are loop_chi2.
  const size_t loops = (edit.loop_edge ? 1 : 0) + edit.additional_loops.size();
  GraphCorrection correction;
  if (options.backend == GraphBackend::kIncremental) {
    absl::StatusOr<IncrementalSolve> solve =
        state.incremental_backend(options.incremental)
            .Solve(state.graph(), state.graph_epoch(), edit.node.T_world_node, new_edges);
    if (!solve.ok()) {
      return absl::InternalError(absl::StrFormat("correcting the graph at node %d: %s",
                                                 edit.node.id.value(), solve.status().message()));
    }
    if (absl::Status applied = ApplyPosesToPoseGraph(solve->poses, graph); !applied.ok()) {
      return applied;
    }
    correction.iterations = 1 + solve->settle_updates;
    correction.backend = absl::StrFormat(
        "incremental%s, %d variables re-eliminated, %d relinearized",
        solve->rebuilt ? " (rebuilt)" : "", solve->update.top_variables, solve->relinearized);
  } else if (options.backend == GraphBackend::kBatch) {
    Se2Problem problem = Se2ProblemFromPoseGraph(graph);
    problem.fixed = Anchors(graph);
    absl::StatusOr<Se2OptimizerResult> result = OptimizeSe2(problem, options.optimizer);
    if (!result.ok()) {
      return absl::InternalError(absl::StrFormat("optimising after closure at node %d: %s",
                                                 edit.node.id.value(), result.status().message()));
    }
    absl::Status applied = ApplyPosesToPoseGraph(result->poses, graph);
    if (!applied.ok()) return applied;
    correction.iterations = result->summary.iterations;
    correction.backend = absl::StrFormat(
        "batch (%s), chi2 %.3g -> %.3g",
        options.optimizer.backend == Se2OptimizerOptions::Backend::kCeres ? "ceres"
                                                                          : "gauss-newton",
        result->summary.initial_chi2, result->summary.final_chi2);
  } else {
    const RelaxationSummary summary = Relax(graph, options.relaxation);
    correction.iterations = summary.iterations;
    correction.backend = "relaxation";
  }
  // Residuals of the new loops at the solution, in g2o's convention.
  for (size_t k = graph.edges.size() - loops; k < graph.edges.size(); ++k) {
    const Se2Edge loop = Se2EdgeFromGraphEdge(graph.edges[k]);
    const Eigen::Vector3d e =
        Se2EdgeError(loop, graph.nodes[static_cast<size_t>(loop.from.value())].T_world_node,
                     graph.nodes[static_cast<size_t>(loop.to.value())].T_world_node);
    correction.loop_chi2.push_back(e.dot(loop.information * e));
  }
  AssignPathVariances(graph);
  for (size_t i = 0; i < graph.nodes.size(); ++i) {
    const GraphNode& after = graph.nodes[i];
    const bool is_new = i + 1 == graph.nodes.size();
    const Pose2 before = is_new ? edit.node.T_world_node : state.graph().nodes[i].T_world_node;
    const double before_variance = is_new ? edit.node.variance : state.graph().nodes[i].variance;
    correction.max_correction_m =
        std::max(correction.max_correction_m, Distance(before, after.T_world_node));
    if (Distance(before, after.T_world_node) > kPoseEpsilon ||
        std::abs(WrapAngle(before.theta - after.T_world_node.theta)) > kPoseEpsilon ||
        std::abs(before_variance - after.variance) > kPoseEpsilon) {
      correction.updates.push_back({after.id, after.T_world_node, after.variance});
    }
  }
  return correction;
}

bool CorrectionInterrupted(const MapState& state, const EngineOptions& options) {
  return options.backend == GraphBackend::kIncremental &&
         state.incremental_backend(options.incremental)
             .Unsettled(state.graph(), state.graph_epoch());
}

void DiscardCorrection(const MapState& state, const EngineOptions& options) {
  if (options.backend == GraphBackend::kIncremental) {
    state.incremental_backend(options.incremental).Invalidate();
  }
}

}  // namespace loopmap::engine_internal
