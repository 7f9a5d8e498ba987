#include "core/engine/map_rebuild.h"

#include <utility>

#include "absl/strings/str_format.h"
#include "base/status_macros.h"
#include "core/appearance/haar_signature.h"
#include "core/appearance/laser/scan_context.h"
#include "core/engine/scan_codec.h"
#include "core/verification/feature_codec.h"
#include "core/verification/laser/icp2d.h"

namespace loopmap {
namespace {

absl::StatusOr<std::unique_ptr<MapState>> BuildState(StoredMap& map, const EngineOptions& options) {
  auto state = std::make_unique<MapState>(map.id, map.name, options.haar.weight_set);
  // Descriptors arrive grouped by node; index them once.
  std::vector<NodeDescriptors> descriptors(map.nodes.size());
  for (const DescriptorRecord& descriptor : map.descriptors) {
    const size_t node = static_cast<size_t>(descriptor.node.value());
    if (node >= map.nodes.size()) {
      return absl::DataLossError(
          absl::StrFormat("map \"%s\": descriptor for unknown node %d", map.name, node));
    }
    NodeDescriptors& into = descriptors[node];
    switch (descriptor.kind) {
      case DescriptorRecordKind::kHaar: {
        LM_ASSIGN_OR_RETURN(into.signature, DecodeHaarSignature(descriptor.data));
        break;
      }
      case DescriptorRecordKind::kOrb: {
        LM_ASSIGN_OR_RETURN(into.features, DecodeFeatures(descriptor.data));
        break;
      }
      case DescriptorRecordKind::kBow:
        into.bag_of_words = true;
        break;
      case DescriptorRecordKind::kDepth: {
        LM_ASSIGN_OR_RETURN(into.depth, DecodeDepth(descriptor.data));
        break;
      }
      case DescriptorRecordKind::kScan: {
        LM_ASSIGN_OR_RETURN(StoredScan scan, DecodeScan(descriptor.data));
        LM_ASSIGN_OR_RETURN(into.scan_context,
                            MakeScanContext(scan.angle_min, scan.angle_increment, scan.ranges,
                                            options.laser.descriptor));
        into.scan_points = ScanToPoints(scan.angle_min, scan.angle_increment, scan.ranges);
        break;
      }
      case DescriptorRecordKind::kRaw:
        break;  // Kept for the client; no index reads it.
    }
  }
  for (size_t i = 0; i < map.nodes.size(); ++i) {
    if (map.nodes[i].id.value() != static_cast<int64_t>(i)) {
      return absl::DataLossError(
          absl::StrFormat("map \"%s\": node ids are not dense at %d", map.name, i));
    }
    state->RestoreNode(map.nodes[i], std::move(descriptors[i]));
  }
  for (const GraphEdge& edge : map.edges) state->RestoreEdge(edge);
  for (const ClosureRecord& closure : map.closures) state->RestoreClosure(closure);
  state->RestoreHead(map.head, map.last_version);
  return state;
}

}  // namespace

absl::StatusOr<std::unique_ptr<MapEngine>> RebuildMapEngine(StoredMap map,
                                                            const EngineOptions& options,
                                                            MapHistory& history) {
  LM_ASSIGN_OR_RETURN(std::unique_ptr<MapState> state, BuildState(map, options));
  // Each robot's planner resumes where its last ack left it.
  for (const std::string& robot_id : state->robot_ids()) {
    LM_ASSIGN_OR_RETURN(PlannerState planner,
                        history.PlannerAfter(robot_id, state->robot(robot_id)->last_seq));
    state->SetPlannerState(robot_id, std::move(planner));
  }
  // Inputs that restorations forced to "no loop closure" stay forced in
  // every later replay.
  InputDirectives directives;
  for (const RestorationRecord& restoration : map.restorations) {
    directives.ForceNoClosure(restoration.forced_robot_id, restoration.forced_seq,
                              absl::StrFormat("closure %d was invalidated (%s)",
                                              restoration.closure.value(), restoration.reason));
  }
  // Approved closures stay approved in every later replay.
  for (const ApprovalRecord& approval : map.approvals) {
    directives.Approve(approval.robot_id, approval.seq,
                       {approval.matched, approval.actor, approval.reason});
  }
  // A closure pending at the last stop gets its restoration point back.
  RestorationPoints points;
  for (const std::string& robot_id : state->robot_ids()) {
    PlannerState planner = state->robot(robot_id)->planner;
    if (!planner.validation) continue;
    // The robot's last ack predates an approval (which writes no ack): the
    // closure it was validating is no longer pending.
    if (const ClosureRecord* closure = state->closure(planner.validation->closure);
        closure == nullptr || closure->state != ClosureState::kPending) {
      planner.validation.reset();
      state->SetPlannerState(robot_id, planner);
      continue;
    }
    LM_ASSIGN_OR_RETURN(RestorationPoint point,
                        LoadRestorationPoint(history, *state, planner.validation->restore_to));
    planner.validation->pre_commit_edges = point.edge_count;
    state->SetPlannerState(robot_id, planner);
    points[planner.validation->closure] = std::move(point);
  }
  return std::make_unique<MapEngine>(std::move(state), options, std::move(points),
                                     std::move(directives));
}

}  // namespace loopmap
