#include "server/store_history.h"

#include "absl/strings/str_format.h"
#include "base/status_macros.h"
#include "core/engine/prepare_keyframe.h"
#include "loopmap/v1/map_service.pb.h"
#include "server/proto_convert.h"
#include "storage/whole_graph_read.h"

namespace loopmap {

absl::StatusOr<PreparedKeyframe> StoreHistory::JournaledInput(const NodeRecord& node) {
  std::optional<JournalEntry> entry;
  if (uncommitted_ != nullptr) {
    for (const JournaledEdit& pending : *uncommitted_) {
      if (pending.journal.robot_id == node.robot_id && pending.journal.seq == node.seq) {
        entry = pending.journal;
      }
    }
  }
  if (!entry) {
    LM_ASSIGN_OR_RETURN(entry, store_.FindJournal(map_.id, node.robot_id, node.seq));
  }
  v1::Keyframe keyframe;
  if (!entry || !keyframe.ParseFromString(entry->input)) {
    return absl::DataLossError(
        absl::StrFormat("map \"%s\": the journaled input of keyframe %d of robot \"%s\" (node %d) "
                        "is missing or corrupt",
                        map_.name, node.seq, node.robot_id, node.id.value()));
  }
  absl::StatusOr<PreparedKeyframe> prepared = PrepareKeyframe(FromProto(keyframe), options_);
  if (!prepared.ok()) {
    return absl::DataLossError(absl::StrFormat("map \"%s\": replaying node %d: %s", map_.name,
                                               node.id.value(), prepared.status().message()));
  }
  input_bytes_[{node.robot_id, node.seq}] = std::move(entry->input);
  return prepared;
}

absl::StatusOr<std::vector<NodeRecord>> StoreHistory::NodesAt(VersionId version,
                                                              size_t* edge_count) {
  LM_ASSIGN_OR_RETURN(GraphPage graph, ReadWholeGraph(store_, map_.id, version, {}));
  *edge_count = graph.edges.size();
  return std::move(graph.nodes);
}

absl::StatusOr<PlannerState> StoreHistory::PlannerAfter(const std::string& robot_id, int64_t seq) {
  std::optional<JournalEntry> entry;
  if (uncommitted_ != nullptr) {
    for (const JournaledEdit& pending : *uncommitted_) {
      if (pending.journal.robot_id == robot_id && pending.journal.seq == seq) {
        entry = pending.journal;
      }
    }
  }
  if (!entry) {
    LM_ASSIGN_OR_RETURN(entry, store_.FindJournal(map_.id, robot_id, seq));
  }
  if (entry && entry->planner) return *entry->planner;
  // Written before the store kept planner states: the ack's navigation says
  // all of it but since_target_chosen_m (0: the next keyframe may retarget).
  v1::KeyframeResult ack;
  if (!entry || !ack.ParseFromString(entry->response)) {
    return absl::DataLossError(
        absl::StrFormat("map \"%s\": the ack of keyframe %d of robot \"%s\" is missing or corrupt",
                        map_.name, seq, robot_id));
  }
  return PlannerStateFromProto(ack.navigation());
}

absl::StatusOr<VersionId> StoreHistory::ParentOf(VersionId version) {
  LM_ASSIGN_OR_RETURN(std::vector<VersionRecord> versions, store_.ListVersions(map_.id));
  for (const VersionRecord& record : versions) {
    if (record.id == version) return record.parent;
  }
  return absl::NotFoundError(
      absl::StrFormat("map \"%s\" has no version %d", map_.name, version.value()));
}

std::string StoreHistory::TakeInputBytes(const std::string& robot_id, int64_t seq) {
  auto it = input_bytes_.find(std::make_pair(robot_id, seq));
  if (it == input_bytes_.end()) return "";
  std::string bytes = std::move(it->second);
  input_bytes_.erase(it);
  return bytes;
}

}  // namespace loopmap
