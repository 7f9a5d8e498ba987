#include "server/restoration.h"

#include <utility>

#include "absl/container/flat_hash_map.h"
#include "absl/strings/str_format.h"
#include "base/status_macros.h"
#include "core/engine/keyframe_processor.h"
#include "core/engine/prepare_keyframe.h"
#include "server/proto_convert.h"

namespace loopmap {
namespace {

struct ReplayInput {
  std::string robot_id;
  int64_t seq = 0;
  std::string bytes;
  PreparedKeyframe prepared;
  bool trigger = false;
};

absl::StatusOr<ReplayInput> ReadJournaledInput(const RestorationContext& context,
                                               const NodeRecord& node) {
  LM_ASSIGN_OR_RETURN(std::optional<JournalEntry> entry,
                      context.store->FindJournal(context.map->id, node.robot_id, node.seq));
  v1::Keyframe keyframe;
  if (!entry || !keyframe.ParseFromString(entry->input)) {
    return absl::DataLossError(
        absl::StrFormat("map \"%s\": the journaled input of keyframe %d of robot \"%s\" (node %d) "
                        "is missing or corrupt",
                        context.map->name, node.seq, node.robot_id, node.id.value()));
  }
  absl::StatusOr<PreparedKeyframe> prepared =
      PrepareKeyframe(FromProto(keyframe), *context.options);
  if (!prepared.ok()) {
    return absl::DataLossError(absl::StrFormat("map \"%s\": replaying node %d: %s",
                                               context.map->name, node.id.value(),
                                               prepared.status().message()));
  }
  return ReplayInput{node.robot_id, node.seq, std::move(entry->input), *std::move(prepared), false};
}

}  // namespace

absl::StatusOr<RestorationOutcome> RestoreAndReplay(MapState& state, RestorationPoints& points,
                                                    ForcedInputs& forced,
                                                    const RestorationContext& context,
                                                    const RestorationRequest& request) {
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
  record.at_micros = context.now_micros;
  const NodeRecord& forced_node = state.node(closure->query);
  record.forced_robot_id = forced_node.robot_id;
  record.forced_seq = forced_node.seq;

  // Every input after the restoration point, in the order it was processed.
  std::vector<ReplayInput> inputs;
  for (size_t i = point.node_count; i < state.node_count(); ++i) {
    LM_ASSIGN_OR_RETURN(ReplayInput input,
                        ReadJournaledInput(context, state.node(NodeId(static_cast<int64_t>(i)))));
    inputs.push_back(std::move(input));
  }
  if (request.trigger != nullptr) {
    inputs.push_back({request.trigger->input.robot_id, request.trigger->input.seq,
                      request.trigger_bytes, *request.trigger, true});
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
  forced.Insert(
      record.forced_robot_id, record.forced_seq,
      absl::StrFormat("closure %d was invalidated (%s)", request.closure.value(), request.reason));

  const size_t point_nodes = point.node_count;
  state.Rewind(std::move(point), /*drop_later_closures=*/false);
  for (const ClosureStateChange& change : record.revocations) state.ApplyClosureChange(change);

  out.batch.emplace_back();  // Carries the record; filled in at the end.
  size_t j = 0;
  while (j < inputs.size()) {
    ReplayInput& input = inputs[j];
    PreparedKeyframe keyframe = input.prepared;  // Applying consumes its descriptors.
    absl::StatusOr<ComputedEdit> computed =
        ComputeKeyframeEdit(state, keyframe, *context.options, context.now_micros,
                            forced.Find(input.robot_id, input.seq));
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
        forced.Insert(inputs[p].robot_id, inputs[p].seq,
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
        out.batch.resize(1 + p);
        out.results.resize(p);
        j = p;
        continue;
      }
      // An older pending closure stays pending: this input is taken as no
      // match, and the validation goes on with the robot's next keyframe.
      keyframe = input.prepared;
      computed = ComputeKeyframeEdit(
          state, keyframe, *context.options, context.now_micros,
          absl::StrFormat("the validation of closure %d is not decided during a replay",
                          nested.value()));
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
    v1::KeyframeResult result =
        ApplyComputedKeyframe(state, *computed, keyframe, *context.options, points, latest);
    JournaledEdit journaled;
    journaled.journal = {input.robot_id, input.seq, input.prepared.input.stamp, input.bytes, ""};
    journaled.edit = std::move(computed->edit);
    journaled.replay = !input.trigger;
    out.batch.push_back(std::move(journaled));
    out.results.push_back(std::move(result));
    ++j;
  }

  record.replayed_inputs = static_cast<int>(inputs.size()) - (request.trigger != nullptr ? 1 : 0);
  record.new_head = state.head();
  v1::Revocation revocation;
  for (const ClosureStateChange& change : record.revocations) {
    revocation.add_revoked_closures(change.closure.value());
  }
  revocation.set_restored_version(record.restored_version.value());
  revocation.set_new_head(record.new_head.value());
  revocation.set_replayed_inputs(record.replayed_inputs);
  revocation.set_reason(record.reason);
  if (request.trigger != nullptr) *out.results.back().mutable_revocation() = revocation;
  for (size_t i = 0; i < out.results.size(); ++i) {
    out.batch[i + 1].journal.response = out.results[i].SerializeAsString();
  }
  if (request.trigger != nullptr) out.trigger_result = out.results.back();
  out.batch[0].restoration = record;
  return out;
}

absl::StatusOr<RestorationPoint> LoadRestorationPoint(MapStore& store, const MapRecord& map,
                                                      const MapState& state, VersionId version) {
  RestorationPoint point;
  point.version = version;
  GraphPageRequest request;
  request.version = version;
  request.limit = 10000;
  std::vector<NodeRecord> nodes;
  for (;;) {
    LM_ASSIGN_OR_RETURN(GraphPage page, store.ReadGraph(map.id, request));
    for (NodeRecord& node : page.nodes) nodes.push_back(std::move(node));
    point.edge_count += page.edges.size();
    if (!page.nodes.empty()) request.after_node = nodes.back().id.value();
    if (!page.edges.empty()) request.after_edge = page.edges.back().edge_id;
    if (!page.more_nodes && !page.more_edges) break;
  }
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
    LM_ASSIGN_OR_RETURN(std::optional<JournalEntry> entry,
                        store.FindJournal(map.id, robot_id, track.last_seq));
    v1::KeyframeResult ack;
    if (!entry || !ack.ParseFromString(entry->response)) {
      return absl::DataLossError(absl::StrFormat(
          "map \"%s\": the ack of keyframe %d of robot \"%s\" is missing or corrupt", map.name,
          track.last_seq, robot_id));
    }
    track.planner = PlannerStateFromProto(ack.navigation());
    // The edges of that validation's own restoration point are not on the
    // wire; the point's edges are a superset that only widens the choice of
    // neighbours to visit.
    if (track.planner.validation) track.planner.validation->pre_commit_edges = point.edge_count;
  }
  return point;
}

}  // namespace loopmap
