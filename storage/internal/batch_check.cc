#include "storage/internal/batch_check.h"

#include <cmath>
#include <optional>
#include <string>

#include "absl/strings/str_cat.h"

namespace loopmap::storage_internal {
namespace {

bool HasNaN(const Pose2& pose) {
  return std::isnan(pose.x) || std::isnan(pose.y) || std::isnan(pose.theta);
}

// Where `edge` has a NaN, as a suffix of its field name ("" for its
// measurement and sigmas), or nullopt.
std::optional<std::string> NaNIn(const GraphEdge& edge) {
  if (HasNaN(edge.T_from_to) || std::isnan(edge.variance) || std::isnan(edge.theta_sigma)) {
    return "";
  }
  if (edge.information) {
    for (double value : *edge.information) {
      if (std::isnan(value)) return ".information";
    }
  }
  return std::nullopt;
}

// The name of the first NaN field of `edit`, or empty.
std::string FirstNaN(const JournaledEdit& item) {
  const KeyframeEdit& edit = item.edit;
  if (std::isnan(item.journal.stamp)) return "journal.stamp";
  if (edit.node.id.valid()) {
    if (std::isnan(edit.node.stamp)) return "node.stamp";
    if (HasNaN(edit.node.T_odom_robot)) return "node.T_odom_robot";
    if (HasNaN(edit.node.T_world_node)) return "node.T_world_node";
    if (std::isnan(edit.node.variance)) return "node.variance";
  }
  if (edit.odometry_edge) {
    if (std::optional<std::string> where = NaNIn(*edit.odometry_edge)) {
      return "odometry_edge" + *where;
    }
  }
  if (edit.loop_edge) {
    if (std::optional<std::string> where = NaNIn(*edit.loop_edge)) return "loop_edge" + *where;
  }
  for (size_t k = 0; k < edit.additional_loops.size(); ++k) {
    if (std::optional<std::string> where = NaNIn(edit.additional_loops[k].edge)) {
      return absl::StrCat("additional_loops[", k, "].edge", *where);
    }
  }
  for (size_t k = 0; k < edit.validation_edges.size(); ++k) {
    if (std::optional<std::string> where = NaNIn(edit.validation_edges[k])) {
      return absl::StrCat("validation_edges[", k, "]", *where);
    }
  }
  for (const PoseUpdate& update : edit.pose_updates) {
    if (HasNaN(update.T_world_node) || std::isnan(update.variance)) {
      return absl::StrCat("pose update of node ", update.node.value());
    }
  }
  for (const ClosureRecord* closure : ClosuresOf(edit)) {
    const ClosureEvidence& evidence = closure->evidence;
    if (std::isnan(evidence.appearance_score) || std::isnan(evidence.distance_m) ||
        HasNaN(evidence.T_matched_query)) {
      return closure == &*edit.closure ? std::string("closure.evidence")
                                       : absl::StrCat("evidence of closure ", closure->id.value());
    }
  }
  for (const CandidateAudit& audit : edit.audit) {
    if (std::isnan(audit.appearance_score) || std::isnan(audit.distance_m) ||
        std::isnan(audit.variance_m)) {
      return absl::StrCat("audit of candidate ", audit.candidate.value());
    }
  }
  return {};
}

std::string FirstMisshapen(const KeyframeEdit& edit) {
  if (!edit.version.id.valid()) {
    if (edit.node.id.valid()) return "a node without a version";
    if (!EdgesOf(edit).empty()) return "an edge without a version";
    if (!edit.descriptors.empty()) return "descriptors without a version";
    if (!edit.pose_updates.empty()) return "pose updates without a version";
    if (!ClosuresOf(edit).empty()) return "a closure without a version";
    if (!edit.closure_changes.empty()) return "closure changes without a version";
  }
  if (edit.node.id.valid() && !edit.node.created_version.valid()) {
    return absl::StrCat("node ", edit.node.id.value(), " without a created_version");
  }
  for (const DescriptorRecord& descriptor : edit.descriptors) {
    if (!descriptor.node.valid()) return "a descriptor without a node";
  }
  for (const PoseUpdate& update : edit.pose_updates) {
    if (!update.node.valid()) return "a pose update without a node";
  }
  for (const ClosureRecord* closure : ClosuresOf(edit)) {
    if (!closure->id.valid()) return "a closure without an id";
    if (!closure->created_version.valid()) {
      return absl::StrCat("closure ", closure->id.value(), " without a created_version");
    }
  }
  if (!edit.additional_loops.empty() &&
      (!edit.closure || edit.closure->state != ClosureState::kAccepted)) {
    return "additional loops without an accepted closure";
  }
  for (const ClosureStateChange& change : edit.closure_changes) {
    if (!change.closure.valid()) return "a closure change without a closure";
  }
  return {};
}

std::string FirstMisshapen(const JournaledEdit& item) {
  if (item.restoration) {
    const RestorationRecord& restoration = *item.restoration;
    if (!restoration.restored_version.valid()) return "a restoration without a restored_version";
    if (!restoration.closure.valid()) return "a restoration without a closure";
    if (restoration.replayed_inputs < 0) {
      return absl::StrCat("a restoration with replayed_inputs ", restoration.replayed_inputs);
    }
    for (const ClosureStateChange& change : restoration.revocations) {
      if (!change.closure.valid()) return "a restoration revoking an invalid closure";
    }
  }
  if (item.approval) {
    const ApprovalRecord& approval = *item.approval;
    if (item.restoration || item.replay) return "an approval with a restoration or a replay";
    if (!approval.closure.valid()) return "an approval without a closure";
    if (approval.version != item.edit.version.id || !approval.version.valid()) {
      return "an approval whose version is not its edit's";
    }
  }
  return FirstMisshapen(item.edit);
}

}  // namespace

std::string DescribeItem(MapId map, size_t index, const JournalEntry& journal) {
  return absl::StrCat("input ", index, " (robot \"", journal.robot_id, "\" seq ", journal.seq,
                      ") of a commit to map ", map.value());
}

absl::Status CheckBatch(MapId map, std::span<const JournaledEdit> batch) {
  if (!map.valid()) return absl::InvalidArgumentError("commit to an invalid map id");
  for (size_t i = 0; i < batch.size(); ++i) {
    if (std::string problem = FirstMisshapen(batch[i]); !problem.empty()) {
      return absl::InvalidArgumentError(
          absl::StrCat(DescribeItem(map, i, batch[i].journal), " has ", problem));
    }
    if (std::string field = FirstNaN(batch[i]); !field.empty()) {
      return absl::InvalidArgumentError(
          absl::StrCat(DescribeItem(map, i, batch[i].journal), " has NaN in ", field));
    }
  }
  return absl::OkStatus();
}

}  // namespace loopmap::storage_internal
