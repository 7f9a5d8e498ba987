#include "core/planning/loop_closing_planner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "absl/strings/str_format.h"

namespace loopmap {
namespace {

// Nodes joined to `node` by an odometry edge: its neighbours before any
// closure was committed against it.
bool IsPreCommitNeighbour(const PoseGraph& graph, NodeId node, NodeId other) {
  for (const GraphEdge& edge : graph.edges) {
    if (edge.kind != EdgeKind::kOdometry) continue;
    if ((edge.from == node && edge.to == other) || (edge.to == node && edge.from == other)) {
      return true;
    }
  }
  return false;
}

// The mapped places, hashed by cell, so that probing where a heading leads
// costs O(1) per probe instead of O(nodes).
class ExploredCells {
 public:
  ExploredCells(const PoseGraph& graph, NodeId self, double radius)
      : radius_(radius), cell_(std::max(radius, 1e-3)) {
    for (const GraphNode& node : graph.nodes) {
      if (node.id != self) cells_[Key(node.T_world_node.x, node.T_world_node.y)].push_back(node);
    }
  }
  bool Explored(double x, double y) const {
    const auto [cx, cy] = Cell(x, y);
    for (int64_t dx = -1; dx <= 1; ++dx) {
      for (int64_t dy = -1; dy <= 1; ++dy) {
        auto it = cells_.find({cx + dx, cy + dy});
        if (it == cells_.end()) continue;
        for (const GraphNode& node : it->second) {
          if (std::hypot(node.T_world_node.x - x, node.T_world_node.y - y) < radius_) return true;
        }
      }
    }
    return false;
  }

 private:
  std::pair<int64_t, int64_t> Cell(double x, double y) const {
    return {static_cast<int64_t>(std::floor(x / cell_)),
            static_cast<int64_t>(std::floor(y / cell_))};
  }
  std::pair<int64_t, int64_t> Key(double x, double y) const { return Cell(x, y); }

  double radius_;
  double cell_;
  absl::flat_hash_map<std::pair<int64_t, int64_t>, std::vector<GraphNode>> cells_;
};

// How much of the way along `heading` is already mapped: the fraction of
// probes at 1..kProbes node spacings ahead that fall on a mapped place.
// Nodes near `exempt` (the target) do not count.
constexpr int kProbes = 4;
double ExploredAhead(const ExploredCells& explored, const Pose2& from, double heading,
                     const PlannerOptions& options, const std::optional<Pose2>& exempt) {
  int hits = 0;
  for (int k = 1; k <= kProbes; ++k) {
    const Pose2 probe{from.x + k * options.node_spacing_m * std::cos(heading),
                      from.y + k * options.node_spacing_m * std::sin(heading), heading};
    if (exempt && Distance(probe, *exempt) < 2 * options.detection_radius_m) continue;
    if (explored.Explored(probe.x, probe.y)) ++hits;
  }
  return static_cast<double>(hits) / kProbes;
}

// Exploring: the least turn onto unmapped ground, looking a few metres
// ahead (a 1 m look-ahead cannot see out of a much-visited area and the
// robot circles in it). Closing: the heading closest to the target's
// bearing, with explored ground as a trade-off.
std::optional<double> ChooseHeading(const PlannerInput& input, const Pose2& robot,
                                    const std::optional<Pose2>& target,
                                    const PlannerOptions& options) {
  if (input.frontier_headings.empty()) return std::nullopt;
  const ExploredCells explored(input.graph, input.robot_node, options.explored_radius_m);
  std::optional<double> best;
  double best_cost = std::numeric_limits<double>::infinity();
  for (double heading : input.frontier_headings) {
    const double aim = target ? std::atan2(target->y - robot.y, target->x - robot.x) : robot.theta;
    const double ahead = ExploredAhead(explored, robot, heading, options, target);
    double cost = std::abs(WrapAngle(heading - aim));
    cost += target ? options.explored_heading_penalty_rad * ahead : 2 * 3.141592653589793 * ahead;
    if (cost < best_cost) {
      best_cost = cost;
      best = WrapAngle(heading);
    }
  }
  return best;
}

// The nodes 1..depth hops from k over the pre-commit edges, by hop count.
// One pass over the edges collects those between nodes near k (keyframes are
// about a node spacing apart, so a node h hops away lies well within 4
// spacings per hop), then the hops are counted in that small subgraph.
std::vector<std::vector<NodeId>> RingsAround(const PoseGraph& graph, const PendingValidation& v,
                                             int depth, const PlannerOptions& options) {
  const size_t edges = std::min(v.pre_commit_edges, graph.edges.size());
  const Pose2& k = graph.nodes[static_cast<size_t>(v.matched.value())].T_world_node;
  const double reach = 4.0 * depth * options.node_spacing_m + options.detection_radius_m;
  auto near_k = [&](NodeId node) {
    return Distance(graph.nodes[static_cast<size_t>(node.value())].T_world_node, k) <= reach;
  };
  absl::flat_hash_map<int64_t, std::vector<NodeId>> adjacent;
  for (size_t e = 0; e < edges; ++e) {
    const GraphEdge& edge = graph.edges[e];
    if (!near_k(edge.from) || !near_k(edge.to)) continue;
    adjacent[edge.from.value()].push_back(edge.to);
    adjacent[edge.to.value()].push_back(edge.from);
  }
  absl::flat_hash_map<int64_t, int> hops = {{v.matched.value(), 0}};
  std::vector<std::vector<NodeId>> rings;
  std::vector<NodeId> frontier = {v.matched};
  for (int h = 1; h <= depth; ++h) {
    std::vector<NodeId> next;
    for (NodeId node : frontier) {
      auto it = adjacent.find(node.value());
      if (it == adjacent.end()) continue;
      for (NodeId other : it->second) {
        if (hops.emplace(other.value(), h).second) next.push_back(other);
      }
    }
    rings.push_back(next);
    frontier = std::move(next);
  }
  return rings;
}

// The node to visit to validate `v`: among the nodes `v.attempt` hops from k
// (immediate neighbours at the first attempt), the one needing the least
// change of heading. Fills v.rings the first time.
std::optional<NodeId> ChooseValidationVisit(const PoseGraph& graph, const Pose2& robot,
                                            PendingValidation& v, const PlannerOptions& options) {
  const int ring = std::max(1, v.attempt);
  if (static_cast<int>(v.rings.size()) < ring) {
    v.rings = RingsAround(graph, v, std::max(ring, v.max_attempts), options);
  }
  std::optional<NodeId> best;
  double best_turn = std::numeric_limits<double>::infinity();
  for (NodeId node : v.rings[static_cast<size_t>(ring - 1)]) {
    const Pose2& p = graph.nodes[static_cast<size_t>(node.value())].T_world_node;
    const double turn = std::abs(WrapAngle(std::atan2(p.y - robot.y, p.x - robot.x) - robot.theta));
    if (turn < best_turn || (turn == best_turn && best && node < *best)) {
      best_turn = turn;
      best = node;
    }
  }
  return best;
}

}  // namespace

const char* PlannerModeName(PlannerMode mode) {
  switch (mode) {
    case PlannerMode::kPureExploration:
      return "pure_exploration";
    case PlannerMode::kLoopClosing:
      return "loop_closing";
    case PlannerMode::kActiveValidation:
      return "active_validation";
  }
  return "unknown";
}

double PlannerOptions::loop_closing_after_m() const { return std::ceil(0.25 * max_travel_m()); }

absl::Status PlannerOptions::Validate() const {
  if (!(drift_rate > 0) || !(detection_radius_m > 0) || !(node_spacing_m > 0) ||
      !(explored_radius_m >= 0)) {
    return absl::InvalidArgumentError("planner options must be positive");
  }
  return absl::OkStatus();
}

PlannerDecision PlanNextStep(const PlannerState& previous, const PlannerInput& input,
                             const PlannerOptions& options) {
  PlannerDecision decision;
  PlannerState& state = decision.state;
  state = previous;
  state.distance_since_closure_m += input.step_m;
  const GraphNode& robot = input.graph.nodes[static_cast<size_t>(input.robot_node.value())];

  // D_F resets only on a valid closure at the target or its pre-commit
  // neighbours; any other closure leaves the robot's plan as it was.
  if (input.closed_with && previous.target &&
      (*input.closed_with == *previous.target ||
       IsPreCommitNeighbour(input.graph, *previous.target, *input.closed_with))) {
    state.distance_since_closure_m = 0.0;
    state.target.reset();
    state.mode = PlannerMode::kPureExploration;
    decision.reason =
        absl::StrFormat("closed at target node %d: D_F reset", previous.target->value());
  }
  if (state.validation) {
    PendingValidation& v = *state.validation;
    state.mode = PlannerMode::kActiveValidation;
    if (!input.decide) return decision;
    decision.target = v.matched;
    decision.target_pose = input.graph.nodes[static_cast<size_t>(v.matched.value())].T_world_node;
    v.visit = ChooseValidationVisit(input.graph, robot.T_world_node, v, options);
    if (v.visit) {
      decision.visit_pose = input.graph.nodes[static_cast<size_t>(v.visit->value())].T_world_node;
      decision.heading = ChooseHeading(input, robot.T_world_node, decision.visit_pose, options);
    }
    decision.reason = absl::StrFormat("validating closure %d (node %d): attempt %d, visit node %d",
                                      v.closure.value(), v.matched.value(), v.attempt + 1,
                                      v.visit ? v.visit->value() : -1);
    return decision;
  }
  // Validation over (validated or restored): the plan resumes.
  if (state.mode == PlannerMode::kActiveValidation) state.mode = PlannerMode::kPureExploration;
  if (state.mode == PlannerMode::kPureExploration &&
      state.distance_since_closure_m > options.loop_closing_after_m()) {
    state.mode = PlannerMode::kLoopClosing;
  }
  if (!input.decide) {
    state.since_target_chosen_m += state.mode == PlannerMode::kLoopClosing ? input.step_m : 0.0;
    decision.target = state.target;
    decision.reason = "replayed: no decision";
    return decision;
  }
  if (state.mode == PlannerMode::kPureExploration) {
    decision.heading = ChooseHeading(input, robot.T_world_node, std::nullopt, options);
    if (decision.reason.empty()) {
      decision.reason =
          absl::StrFormat("exploring: D_F %.1f m <= D_I %.0f m", state.distance_since_closure_m,
                          options.loop_closing_after_m());
    }
    return decision;
  }

  // Loop closing + exploration: keep a recent target, else choose one.
  state.since_target_chosen_m += input.step_m;
  if (state.target && !input.closed_with &&
      state.since_target_chosen_m < options.retarget_every_m &&
      static_cast<size_t>(state.target->value()) < input.graph.nodes.size()) {
    decision.target = state.target;
    decision.target_pose =
        input.graph.nodes[static_cast<size_t>(state.target->value())].T_world_node;
    decision.reason = "keeping the target chosen within the last few metres";
    decision.heading = ChooseHeading(input, robot.T_world_node, decision.target_pose, options);
    return decision;
  }
  state.since_target_chosen_m = 0.0;
  const double d_f = state.distance_since_closure_m;
  const double d_max = options.max_travel_m();
  std::optional<size_t> l0, h_first_reachable, h_nearest;
  double h_nearest_distance = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < input.graph.nodes.size(); ++i) {
    const GraphNode& node = input.graph.nodes[i];
    if (node.id == input.robot_node) continue;
    if (!l0 || node.variance < input.graph.nodes[*l0].variance) l0 = i;
    if (node.variance < 0.5 * robot.variance) {
      const double d_e = Distance(node.T_world_node, robot.T_world_node);
      if (d_f + d_e < d_max &&
          (!h_first_reachable || node.variance < input.graph.nodes[*h_first_reachable].variance)) {
        h_first_reachable = i;
      }
      if (d_e < h_nearest_distance) {
        h_nearest_distance = d_e;
        h_nearest = i;
      }
    }
  }
  std::optional<size_t> chosen;
  if (l0) {
    const double d_e0 = Distance(input.graph.nodes[*l0].T_world_node, robot.T_world_node);
    if (d_e0 + d_f < d_max) {
      chosen = l0;
      decision.reason =
          absl::StrFormat("D_E[0] %.1f + D_F %.1f < D_max %.0f: lowest variance", d_e0, d_f, d_max);
    }
  }
  if (!chosen && d_f < d_max && h_first_reachable) {
    chosen = h_first_reachable;
    decision.reason = "lowest-variance node of H within D_max";
  }
  if (!chosen && h_nearest) {
    chosen = h_nearest;
    decision.reason = "nearest node of H";
  }
  if (!chosen && l0) {
    chosen = l0;
    decision.reason = "H empty: lowest-variance node";
  }
  if (chosen) {
    state.target = input.graph.nodes[*chosen].id;
    decision.target = state.target;
    decision.target_pose = input.graph.nodes[*chosen].T_world_node;
  }
  decision.heading =
      ChooseHeading(input, robot.T_world_node,
                    chosen ? std::optional<Pose2>(decision.target_pose) : std::nullopt, options);
  return decision;
}

}  // namespace loopmap
