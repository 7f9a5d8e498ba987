// Translation between the wire messages (loopmap.v1) and loopmap's own
// records. The only place that knows both; no logic beyond field mapping.
#ifndef LOOPMAP_SERVER_PROTO_CONVERT_H_
#define LOOPMAP_SERVER_PROTO_CONVERT_H_

#include "core/engine/keyframe_input.h"
#include "core/engine/keyframe_step.h"
#include "core/engine/map_state.h"
#include "core/graph/node_diff.h"
#include "core/map_edit.h"
#include "core/planning/loop_closing_planner.h"
#include "loopmap/v1/map_service.pb.h"
#include "storage/map_store.h"

namespace loopmap {

KeyframeInput FromProto(const v1::Keyframe& keyframe);

v1::Pose2D ToProto(const Pose2& pose);
v1::GraphNode ToProto(const NodeRecord& node);
v1::GraphEdge ToProto(const GraphEdge& edge);
v1::Closure ToProto(const ClosureRecord& closure);
v1::CandidateAuditRecord ToProto(const CandidateAudit& audit);
v1::VersionInfo ToProto(const VersionRecord& version);
v1::NodeMove ToProto(const NodeMove& move);

v1::NavigationTarget ToProto(const PlannerDecision& decision);
PlannerState PlannerStateFromProto(const v1::NavigationTarget& navigation);

// The ack of one applied keyframe.
v1::KeyframeResult ToProto(const KeyframeOutcome& outcome);
// What the robots are told of a restoration.
v1::Revocation ToProto(const RestorationRecord& restoration);

}  // namespace loopmap

#endif  // LOOPMAP_SERVER_PROTO_CONVERT_H_
