#include "core/engine/restoration.h"

#include <algorithm>
#include <utility>

#include "absl/container/flat_hash_map.h"
#include "absl/strings/str_format.h"
#include "base/status_macros.h"
#include "core/engine/keyframe_processor.h"

namespace loopmap {
namespace {

struct ReplayInput {
  std::string robot_id;
  int64_t seq = 0;
  PreparedKeyframe prepared;
  bool trigger = false;
};

}  // namespace

absl::StatusOr<RestorationOutcome> RestoreAndReplay(
    MapState& state, RestorationPoints& points, InputDirectives& directives, MapHistory& history,
    const EngineOptions& options, int64_t now_micros, const RestorationRequest& request) {
  const ClosureRecord* closure = state.closure(request.closure);
  auto point_it = points.find(request.closure);
  if (closure == nullptr || point_it == points.end()) {
    return absl::InternalError(
        absl::StrFormat("closure %d has no restoration point", request.closure.value()));
  }
  RestorationPoint point = std::move(point_it->second);
  points.erase(point_it);

  RestorationOutcome out;
  RestorationRecord& record = out.record;
  record.closure = request.closure;
  record.restored_version = point.version;
  record.actor = request.actor;
  record.reason = request.reason;
  record.at_micros = now_micros;
  const NodeRecord& forced_node = state.node(closure->query);
  record.forced_robot_id = forced_node.robot_id;
  record.forced_seq = forced_node.seq;

  // Every input after the restoration point, in the order it was processed.
  std::vector<ReplayInput> inputs;
  for (size_t i = point.node_count; i < state.node_count(); ++i) {
    const NodeRecord& node = state.node(NodeId(static_cast<int64_t>(i)));
    LM_ASSIGN_OR_RETURN(PreparedKeyframe prepared, history.JournaledInput(node));
    inputs.push_back({node.robot_id, node.seq, std::move(prepared), false});
  }
  if (request.trigger != nullptr) {
    inputs.push_back(
        {request.trigger->input.robot_id, request.trigger->input.seq, *request.trigger, true});
  }

  // The closure, and every closure made after the point, leave the map.
  record.revocations.push_back(
      {request.closure, ClosureState::kRevoked, request.actor, "invalidated: " + request.reason});
  for (const ClosureRecord& later : state.closures()) {
    if (later.id == request.closure || later.created_version.value() <= point.version.value()) {
      continue;
    }
    if (later.state != ClosureState::kAccepted && later.state != ClosureState::kPending) continue;
    record.revocations.push_back(
        {later.id, ClosureState::kRevoked, request.actor,
         absl::StrFormat("made after the restoration point (version %d) of closure %d; replayed",
                         point.version.value(), request.closure.value())});
    points.erase(later.id);
  }
  directives.ForceNoClosure(
      record.forced_robot_id, record.forced_seq,
      absl::StrFormat("closure %d was invalidated (%s)", request.closure.value(), request.reason));

  const size_t point_nodes = point.node_count;
  state.Rewind(std::move(point), /*drop_later_closures=*/false);
  for (const ClosureStateChange& change : record.revocations) state.ApplyClosureChange(change);

  size_t j = 0;
  while (j < inputs.size()) {
    ReplayInput& input = inputs[j];
    PreparedKeyframe keyframe = input.prepared;  // Applying consumes its descriptors.
    absl::StatusOr<ComputedEdit> computed = ComputeKeyframeEdit(
        state, keyframe, options, now_micros, directives.Find(input.robot_id, input.seq));
    if (!computed.ok()) return computed.status();
    if (computed->invalidation) {
      const ClosureId nested = computed->invalidation->closure;
      const ClosureRecord* nested_closure = state.closure(nested);
      auto nested_point = points.find(nested);
      if (nested_closure != nullptr && nested_point != points.end() &&
          nested_closure->query.value() >= static_cast<int64_t>(point_nodes)) {
        // A closure made pending by this very replay was invalidated by a
        // later replayed input: restore it too. It was never persisted, so
        // it simply never happened; its input is forced like the first.
        const size_t p = static_cast<size_t>(nested_closure->query.value()) - point_nodes;
        directives.ForceNoClosure(
            inputs[p].robot_id, inputs[p].seq,
            absl::StrFormat("a closure it made during the replay of closure %d's "
                            "restoration was invalidated (%s)",
                            request.closure.value(), computed->invalidation->reason));
        const size_t closures_kept = nested_point->second.closure_count;
        state.Rewind(std::move(nested_point->second), /*drop_later_closures=*/true);
        points.erase(nested_point);
        // Closures made after it never happened: their ids will be reused.
        absl::erase_if(points, [&](const auto& entry) {
          return entry.first.value() > static_cast<int64_t>(closures_kept);
        });
        out.steps.resize(p);
        j = p;
        continue;
      }
      // An older pending closure stays pending: this input is taken as no
      // match, and the validation goes on with the robot's next keyframe.
      keyframe = input.prepared;
      InputDirective undecided;
      undecided.no_closure = absl::StrFormat(
          "the validation of closure %d is not decided during a replay", nested.value());
      computed = ComputeKeyframeEdit(state, keyframe, options, now_micros, undecided);
      if (!computed.ok()) return computed.status();
    }
    if (!input.trigger) {
      computed->edit.version.cause =
          absl::StrFormat("replay after restoring closure %d: %s", request.closure.value(),
                          computed->edit.version.cause);
    }
    // Only each robot's latest input chooses a target: the others' choices
    // would be O(nodes) each and answer a robot that has moved on.
    bool latest = true;
    for (size_t later = j + 1; later < inputs.size() && latest; ++later) {
      latest = inputs[later].robot_id != input.robot_id;
    }
    out.steps.push_back(
        {input.robot_id, input.seq, input.prepared.input.stamp, input.trigger,
         ApplyComputedKeyframe(state, *computed, keyframe, options, points, latest)});
    ++j;
  }

  record.replayed_inputs = static_cast<int>(inputs.size()) - (request.trigger != nullptr ? 1 : 0);
  record.new_head = state.head();
  return out;
}

absl::StatusOr<RestorationPoint> LoadRestorationPoint(MapHistory& history, const MapState& state,
                                                      VersionId version) {
  RestorationPoint point;
  point.version = version;
  LM_ASSIGN_OR_RETURN(const std::vector<NodeRecord> nodes,
                      history.NodesAt(version, &point.edge_count));
  point.node_count = nodes.size();
  point.closure_count = state.closures().size();
  point.haar_count = state.haar_count_at(std::min(point.node_count, state.node_count()));
  for (const NodeRecord& node : nodes) {
    point.poses.push_back({node.id, node.T_world_node, node.variance});
    RobotTrack& track = point.robots[node.robot_id];
    track.last_seq = node.seq;
    track.last_node = node.id;
    track.last_T_odom_robot = node.T_odom_robot;
  }
  for (auto& [robot_id, track] : point.robots) {
    LM_ASSIGN_OR_RETURN(track.planner, history.PlannerAfter(robot_id, track.last_seq));
    // The edges of that validation's own restoration point are not kept;
    // the point's edges are a superset that only widens the choice of
    // neighbours to visit.
    if (track.planner.validation) track.planner.validation->pre_commit_edges = point.edge_count;
  }
  return point;
}

}  // namespace loopmap
