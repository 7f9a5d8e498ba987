#include "core/engine/incremental_backend.h"

#include <cmath>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/graph/optimizer/se2_problem.h"

namespace loopmap {
namespace {

// The map keeps a pose the backend computed unless it moved by more than
// keyframe_processor.cc's 1e-9, so a mirrored pose is within that of the
// estimate; anything farther was set by something else.
constexpr double kMirrorTolerance = 1e-8;

bool Near(const Pose2& a, const Pose2& b) {
  return std::abs(a.x - b.x) <= kMirrorTolerance && std::abs(a.y - b.y) <= kMirrorTolerance &&
         std::abs(WrapAngle(a.theta - b.theta)) <= kMirrorTolerance;
}

}  // namespace

absl::Status IncrementalBackendOptions::Validate() const {
  if (absl::Status status = smoother.Validate(); !status.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("smoother.", status.message()));
  }
  if (max_settle_variables < 0) {
    return absl::InvalidArgumentError(
        absl::StrFormat("max_settle_variables must be >= 0, got %d", max_settle_variables));
  }
  if (max_settle_updates < 0) {
    return absl::InvalidArgumentError(
        absl::StrFormat("max_settle_updates must be >= 0, got %d", max_settle_updates));
  }
  return absl::OkStatus();
}

bool IncrementalBackend::Mirrors(const PoseGraph& graph, uint64_t epoch) const {
  if (!smoother_ || epoch != epoch_) return false;
  const size_t held = static_cast<size_t>(smoother_->num_nodes());
  if (held > graph.nodes.size() || edges_ > graph.edges.size()) return false;
  for (size_t k = 0; k < held; ++k) {
    if (!Near(smoother_->Estimate(NodeId(static_cast<int64_t>(k))), graph.nodes[k].T_world_node)) {
      return false;
    }
  }
  return true;
}

absl::StatusOr<IncrementalSolve> IncrementalBackend::Solve(
    const PoseGraph& graph, uint64_t epoch, const Pose2& new_node,
    const std::vector<GraphEdge>& new_edges) {
  IncrementalSolve solve;
  unsettled_ = false;
  if (graph.nodes.empty()) {
    return absl::InvalidArgumentError("the incremental backend needs a graph with a first node");
  }
  if (!Mirrors(graph, epoch)) {
    absl::StatusOr<IncrementalSmoother> created =
        IncrementalSmoother::Create(graph.nodes[0].T_world_node, options_.smoother);
    if (!created.ok()) return created.status();
    smoother_.emplace(*std::move(created));
    epoch_ = epoch;
    edges_ = 0;
    solve.rebuilt = true;
    ++rebuilds_;
  }
  // What the map gained since the smoother last saw it, then the edit.
  const int64_t first_new = smoother_->num_nodes();
  std::vector<Pose2> poses;
  for (size_t k = static_cast<size_t>(first_new); k < graph.nodes.size(); ++k) {
    poses.push_back(graph.nodes[k].T_world_node);
  }
  poses.push_back(new_node);
  std::vector<Se2Edge> edges;
  std::vector<bool> has_odometry(poses.size(), false);
  auto add = [&](const GraphEdge& edge) {
    edges.push_back(Se2EdgeFromGraphEdge(edge));
    // A node's odometry edge arrives with the node, so the new edges say
    // which new nodes are a robot's first.
    if (edge.kind == EdgeKind::kOdometry && edge.to.value() >= first_new) {
      has_odometry[static_cast<size_t>(edge.to.value() - first_new)] = true;
    }
  };
  for (size_t e = edges_; e < graph.edges.size(); ++e) add(graph.edges[e]);
  for (const GraphEdge& edge : new_edges) add(edge);
  std::vector<NodeId> anchors;
  for (size_t k = 0; k < poses.size(); ++k) {
    if (!has_odometry[k]) anchors.push_back(NodeId(first_new + static_cast<int64_t>(k)));
  }
  absl::StatusOr<IncrementalUpdateSummary> update = smoother_->Update(poses, edges, anchors);
  if (!update.ok()) {
    // Bad input changes nothing in the smoother, but INTERNAL leaves it
    // unusable: drop it either way and rebuild next time.
    smoother_.reset();
    return absl::Status(update.status().code(),
                        absl::StrFormat("incremental backend: %s", update.status().message()));
  }
  edges_ = graph.edges.size() + new_edges.size();
  solve.update = *update;
  solve.relinearized = update->relinearized;
  // With max_settle_updates 0 iSAM2's single step is what is published,
  // now and later: nothing to resume.
  solve.unsettled = options_.max_settle_updates > 0;
  while (solve.settle_updates < options_.max_settle_updates &&
         (options_.max_settle_variables == 0 ||
          solve.settle_variables < options_.max_settle_variables)) {
    absl::StatusOr<IncrementalUpdateSummary> settle = smoother_->Update({}, {});
    if (!settle.ok()) {
      smoother_.reset();
      return absl::Status(settle.status().code(),
                          absl::StrFormat("incremental backend: %s", settle.status().message()));
    }
    ++solve.settle_updates;
    solve.settle_variables += settle->top_variables;
    solve.relinearized += settle->relinearized;
    if (settle->relinearized == 0 && settle->deferred == 0) {
      solve.unsettled = false;
      break;
    }
  }
  unsettled_ = solve.unsettled;
  solve.poses = smoother_->Estimate();
  return solve;
}

}  // namespace loopmap
