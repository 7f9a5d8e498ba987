#include "core/graph/relaxation.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/types.h"

namespace loopmap {
namespace {

// One direction of one edge, as seen from the node being updated.
struct Link {
  int neighbour;           // Index of the neighbour j.
  Pose2 T_neighbour_self;  // Where j's frame places this node.
  double variance;         // Edge variance v_edge (metres).
  double theta_weight;     // 1 / theta_sigma^2.
};

// Compressed adjacency: links of node i are links[offsets[i], offsets[i+1]).
struct Adjacency {
  std::vector<size_t> offsets;
  std::vector<Link> links;
  int ignored_edges = 0;
};

bool IsUsable(const GraphEdge& edge, int64_t num_nodes) {
  const int64_t from = edge.from.value(), to = edge.to.value();
  return from >= 0 && from < num_nodes && to >= 0 && to < num_nodes && from != to &&
         std::isfinite(edge.T_from_to.x) && std::isfinite(edge.T_from_to.y) &&
         std::isfinite(edge.T_from_to.theta) && std::isfinite(edge.variance) &&
         edge.variance >= 0.0 && std::isfinite(edge.theta_sigma) && edge.theta_sigma >= 0.0;
}

Adjacency BuildAdjacency(const PoseGraph& graph, const RelaxationOptions& options) {
  const int64_t num_nodes = static_cast<int64_t>(graph.nodes.size());
  Adjacency adjacency;
  std::vector<size_t> degree(num_nodes + 1, 0);
  for (const GraphEdge& edge : graph.edges) {
    if (!IsUsable(edge, num_nodes)) {
      ++adjacency.ignored_edges;
      continue;
    }
    ++degree[edge.from.value()];
    ++degree[edge.to.value()];
  }
  adjacency.offsets.assign(num_nodes + 1, 0);
  for (int64_t i = 0; i < num_nodes; ++i) {
    adjacency.offsets[i + 1] = adjacency.offsets[i] + degree[i];
  }
  adjacency.links.resize(adjacency.offsets[num_nodes]);
  std::vector<size_t> next(adjacency.offsets.begin(), adjacency.offsets.end() - 1);
  for (const GraphEdge& edge : graph.edges) {
    if (!IsUsable(edge, num_nodes)) continue;
    const int from = static_cast<int>(edge.from.value());
    const int to = static_cast<int>(edge.to.value());
    const double sigma = std::max(edge.theta_sigma, options.min_theta_sigma);
    const double theta_weight = 1.0 / (sigma * sigma);
    adjacency.links[next[to]++] = {from, edge.T_from_to, edge.variance, theta_weight};
    adjacency.links[next[from]++] = {to, Inverse(edge.T_from_to), edge.variance, theta_weight};
  }
  return adjacency;
}

struct SweepResult {
  double max_step_m = 0.0;
  double max_heading_step_rad = 0.0;
};

SweepResult Sweep(const Adjacency& adjacency, const RelaxationOptions& options,
                  std::vector<GraphNode>& nodes) {
  SweepResult result;
  // Node 0 is the gauge anchor.
  for (size_t i = 1; i < nodes.size(); ++i) {
    const size_t begin = adjacency.offsets[i], end = adjacency.offsets[i + 1];
    if (begin == end) continue;
    GraphNode& node = nodes[i];
    const double theta_ref = node.T_world_node.theta;
    double sum_w = 0.0, sum_wx = 0.0, sum_wy = 0.0;
    double sum_tw = 0.0, sum_tw_dtheta = 0.0;
    for (size_t k = begin; k < end; ++k) {
      const Link& link = adjacency.links[k];
      const GraphNode& neighbour = nodes[link.neighbour];
      const Pose2 T_world_estimate = Compose(neighbour.T_world_node, link.T_neighbour_self);
      const double v = std::max(neighbour.variance + link.variance, options.min_variance);
      const double w = 1.0 / v;
      sum_w += w;
      sum_wx += w * T_world_estimate.x;
      sum_wy += w * T_world_estimate.y;
      // Unwrap each estimate to within +-pi of the current heading.
      sum_tw += link.theta_weight;
      sum_tw_dtheta += link.theta_weight * WrapAngle(T_world_estimate.theta - theta_ref);
    }
    const double n = static_cast<double>(end - begin);
    const double new_x = sum_wx / sum_w, new_y = sum_wy / sum_w;
    result.max_step_m = std::max(
        result.max_step_m, std::hypot(new_x - node.T_world_node.x, new_y - node.T_world_node.y));
    node.T_world_node.x = new_x;
    node.T_world_node.y = new_y;
    node.variance = std::max(n / sum_w, options.min_variance);
    if (options.relax_orientation) {
      const double dtheta = sum_tw_dtheta / sum_tw;
      result.max_heading_step_rad = std::max(result.max_heading_step_rad, std::abs(dtheta));
      node.T_world_node.theta = WrapAngle(theta_ref + dtheta);
    } else {
      node.T_world_node.theta = WrapAngle(theta_ref);
    }
  }
  return result;
}

}  // namespace

absl::Status RelaxationOptions::Validate() const {
  if (iterations < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("RelaxationOptions.iterations must be >= 0, got ", iterations));
  }
  if (!std::isfinite(min_variance) || min_variance <= 0.0) {
    return absl::InvalidArgumentError(
        absl::StrCat("RelaxationOptions.min_variance must be finite and > 0, got ", min_variance));
  }
  if (!std::isfinite(min_theta_sigma) || min_theta_sigma <= 0.0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "RelaxationOptions.min_theta_sigma must be finite and > 0, got ", min_theta_sigma));
  }
  if (!std::isfinite(convergence_tolerance_m) || convergence_tolerance_m < 0.0 ||
      !std::isfinite(convergence_tolerance_rad) || convergence_tolerance_rad < 0.0) {
    return absl::InvalidArgumentError(
        absl::StrCat("RelaxationOptions convergence tolerances must be finite and >= 0, got ",
                     convergence_tolerance_m, " m and ", convergence_tolerance_rad, " rad"));
  }
  return absl::OkStatus();
}

RelaxationSummary Relax(PoseGraph& graph, const RelaxationOptions& options) {
  RelaxationSummary summary;
  if (!options.Validate().ok() || graph.nodes.empty()) return summary;

  const Adjacency adjacency = BuildAdjacency(graph, options);
  summary.ignored_edges = adjacency.ignored_edges;
  std::vector<Pose2> initial(graph.nodes.size());
  for (size_t i = 0; i < graph.nodes.size(); ++i) initial[i] = graph.nodes[i].T_world_node;

  const bool early_stop =
      options.convergence_tolerance_m > 0.0 || options.convergence_tolerance_rad > 0.0;
  for (int it = 0; it < options.iterations; ++it) {
    const SweepResult sweep = Sweep(adjacency, options, graph.nodes);
    summary.iterations = it + 1;
    summary.final_max_step_m = sweep.max_step_m;
    summary.final_max_heading_step_rad = sweep.max_heading_step_rad;
    if (early_stop && sweep.max_step_m <= options.convergence_tolerance_m &&
        sweep.max_heading_step_rad <= options.convergence_tolerance_rad) {
      break;
    }
  }

  double sum_correction = 0.0;
  for (size_t i = 0; i < graph.nodes.size(); ++i) {
    const Pose2& now = graph.nodes[i].T_world_node;
    const double correction = Distance(now, initial[i]);
    sum_correction += correction;
    summary.max_correction_m = std::max(summary.max_correction_m, correction);
    summary.max_heading_correction_rad = std::max(
        summary.max_heading_correction_rad, std::abs(WrapAngle(now.theta - initial[i].theta)));
  }
  summary.mean_correction_m = sum_correction / static_cast<double>(graph.nodes.size());
  return summary;
}

}  // namespace loopmap
