#include "core/graph/optimizer/se2_problem.h"

#include <algorithm>
#include <cmath>

#include "Eigen/Cholesky"
#include "absl/strings/str_format.h"
#include "core/graph/optimizer/edge_information.h"

namespace loopmap {
namespace {

bool Finite(const Pose2& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.theta);
}

}  // namespace

absl::Status Se2Problem::Validate() const {
  const int64_t n = num_nodes();
  for (int64_t k = 0; k < n; ++k) {
    if (!Finite(poses[k])) {
      return absl::InvalidArgumentError(absl::StrFormat("node %d has a non-finite pose", k));
    }
  }
  for (size_t k = 0; k < edges.size(); ++k) {
    const Se2Edge& e = edges[k];
    if (e.from.value() < 0 || e.from.value() >= n || e.to.value() < 0 || e.to.value() >= n) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "edge %d (%d -> %d) names a node outside [0, %d)", k, e.from.value(), e.to.value(), n));
    }
    if (e.from == e.to) {
      return absl::InvalidArgumentError(
          absl::StrFormat("edge %d joins node %d to itself", k, e.from.value()));
    }
    if (!Finite(e.T_from_to) || !e.information.allFinite()) {
      return absl::InvalidArgumentError(
          absl::StrFormat("edge %d (%d -> %d) has a non-finite measurement or information", k,
                          e.from.value(), e.to.value()));
    }
    if ((e.information - e.information.transpose()).cwiseAbs().maxCoeff() >
        1e-9 * std::max(1.0, e.information.cwiseAbs().maxCoeff())) {
      return absl::InvalidArgumentError(
          absl::StrFormat("edge %d (%d -> %d) has a non-symmetric information matrix", k,
                          e.from.value(), e.to.value()));
    }
    Eigen::LLT<Eigen::Matrix3d> llt(e.information);
    if (llt.info() != Eigen::Success) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "edge %d (%d -> %d) has an information matrix that is not positive definite", k,
          e.from.value(), e.to.value()));
    }
  }
  for (NodeId id : fixed) {
    if (id.value() < 0 || id.value() >= n) {
      return absl::InvalidArgumentError(
          absl::StrFormat("fixed node %d is outside [0, %d)", id.value(), n));
    }
  }
  return absl::OkStatus();
}

Eigen::Vector3d Se2EdgeError(const Se2Edge& edge, const Pose2& T_world_from,
                             const Pose2& T_world_to) {
  const Pose2 T_z_to = Compose(Inverse(edge.T_from_to), Between(T_world_from, T_world_to));
  return {T_z_to.x, T_z_to.y, WrapAngle(T_z_to.theta)};
}

double Se2EdgeChi2(const Se2Edge& edge, const std::vector<Pose2>& poses) {
  const Eigen::Vector3d e =
      Se2EdgeError(edge, poses.at(edge.from.value()), poses.at(edge.to.value()));
  return e.dot(edge.information * e);
}

double PositionRmse(const std::vector<Pose2>& a, const std::vector<Pose2>& b) {
  if (a.empty()) return 0.0;
  double sum = 0;
  for (size_t k = 0; k < a.size() && k < b.size(); ++k) sum += std::pow(Distance(a[k], b[k]), 2);
  return std::sqrt(sum / static_cast<double>(a.size()));
}

double Se2Chi2(const Se2Problem& problem, const std::vector<Pose2>& poses) {
  double chi2 = 0.0;
  for (const Se2Edge& edge : problem.edges) chi2 += Se2EdgeChi2(edge, poses);
  return chi2;
}

Se2Edge Se2EdgeFromGraphEdge(const GraphEdge& g, double min_sigma) {
  Se2Edge e;
  e.from = g.from;
  e.to = g.to;
  e.kind = g.kind;
  e.T_from_to = g.T_from_to;
  e.information = EdgeInformation(g, min_sigma);
  return e;
}

Se2Problem Se2ProblemFromPoseGraph(const PoseGraph& graph, double min_sigma) {
  Se2Problem problem;
  problem.poses.reserve(graph.nodes.size());
  for (const GraphNode& node : graph.nodes) problem.poses.push_back(node.T_world_node);
  problem.edges.reserve(graph.edges.size());
  for (const GraphEdge& g : graph.edges)
    problem.edges.push_back(Se2EdgeFromGraphEdge(g, min_sigma));
  if (!problem.poses.empty()) problem.fixed.push_back(NodeId(0));
  return problem;
}

absl::Status ApplyPosesToPoseGraph(const std::vector<Pose2>& poses, PoseGraph& graph) {
  if (poses.size() != graph.nodes.size()) {
    return absl::InvalidArgumentError(absl::StrFormat("%d optimised poses for a graph of %d nodes",
                                                      poses.size(), graph.nodes.size()));
  }
  for (size_t k = 0; k < poses.size(); ++k) {
    graph.nodes[k].T_world_node = {poses[k].x, poses[k].y, WrapAngle(poses[k].theta)};
  }
  return absl::OkStatus();
}

}  // namespace loopmap
