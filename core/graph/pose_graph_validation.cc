#include "core/graph/pose_graph_validation.h"

#include <cmath>
#include <cstddef>
#include <cstdint>

#include "absl/strings/str_cat.h"

namespace loopmap {
namespace {

bool IsFinite(const Pose2& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.theta);
}

bool IsNonNegativeFinite(double v) { return std::isfinite(v) && v >= 0.0; }

}  // namespace

absl::Status ValidatePoseGraph(const PoseGraph& graph) {
  const int64_t num_nodes = static_cast<int64_t>(graph.nodes.size());
  for (int64_t i = 0; i < num_nodes; ++i) {
    const GraphNode& node = graph.nodes[i];
    if (node.id != NodeId(i)) {
      return absl::InvalidArgumentError(
          absl::StrCat("node at index ", i, " has id ", node.id.value(), "; ids must be dense"));
    }
    if (!IsFinite(node.T_world_node)) {
      return absl::InvalidArgumentError(absl::StrCat("node ", i, " has a non-finite pose"));
    }
    if (!IsNonNegativeFinite(node.variance)) {
      return absl::InvalidArgumentError(
          absl::StrCat("node ", i, " has variance ", node.variance, "; must be finite and >= 0"));
    }
  }
  for (size_t e = 0; e < graph.edges.size(); ++e) {
    const GraphEdge& edge = graph.edges[e];
    const int64_t from = edge.from.value(), to = edge.to.value();
    if (from < 0 || from >= num_nodes || to < 0 || to >= num_nodes) {
      return absl::InvalidArgumentError(absl::StrCat("edge ", e, " (", from, " -> ", to,
                                                     ") references a missing node; graph has ",
                                                     num_nodes, " nodes"));
    }
    if (from == to) {
      return absl::InvalidArgumentError(absl::StrCat("edge ", e, " is a self-loop on node ", from));
    }
    if (!IsFinite(edge.T_from_to)) {
      return absl::InvalidArgumentError(
          absl::StrCat("edge ", e, " (", from, " -> ", to, ") has a non-finite measurement"));
    }
    if (!IsNonNegativeFinite(edge.variance) || !IsNonNegativeFinite(edge.theta_sigma)) {
      return absl::InvalidArgumentError(
          absl::StrCat("edge ", e, " (", from, " -> ", to, ") has variance ", edge.variance,
                       " and theta_sigma ", edge.theta_sigma, "; both must be finite and >= 0"));
    }
    if (edge.information) {
      for (double value : *edge.information) {
        if (!std::isfinite(value)) {
          return absl::InvalidArgumentError(absl::StrCat("edge ", e, " (", from, " -> ", to,
                                                         ") has a non-finite information entry"));
        }
      }
    }
  }
  return absl::OkStatus();
}

}  // namespace loopmap
