#include "storage/sqlite/sqlite_edit_writer.h"

#include <optional>
#include <string>

#include "absl/strings/str_cat.h"
#include "base/status_macros.h"
#include "storage/audit_thresholds_json.h"
#include "storage/internal/batch_check.h"
#include "storage/sqlite/record_codec.h"

namespace loopmap::sqlite_internal {
namespace {

constexpr char kMapExists[] = "SELECT 1 FROM maps WHERE map_id = ?1";
constexpr char kNextEdgeId[] = "SELECT COALESCE(MAX(edge_id) + 1, 0) FROM edges WHERE map_id = ?1";
constexpr char kInsertJournal[] =
    "INSERT INTO journal (map_id, robot_id, seq, stamp, input, response) "
    "VALUES (?1, ?2, ?3, ?4, ?5, ?6)";
constexpr char kInsertVersion[] =
    "INSERT INTO map_versions (map_id, version, parent, cause, created_micros) "
    "VALUES (?1, ?2, ?3, ?4, ?5)";
constexpr char kInsertNode[] =
    "INSERT INTO nodes (map_id, node_id, created_version, robot_id, seq, stamp, odom_x, odom_y, "
    "odom_theta) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9)";
// A PoseUpdate of a node created in the same edit supersedes its creation pose.
constexpr char kUpsertPose[] =
    "INSERT INTO node_poses (map_id, node_id, version, x, y, theta, variance) "
    "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7) ON CONFLICT (map_id, node_id, version) DO UPDATE SET "
    "x = excluded.x, y = excluded.y, theta = excluded.theta, variance = excluded.variance";
constexpr char kInsertEdge[] =
    "INSERT INTO edges (map_id, edge_id, from_node, to_node, kind, x, y, theta, variance, "
    "theta_sigma, created_version, information) "
    "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12)";
constexpr char kInsertDescriptor[] =
    "INSERT INTO descriptors (map_id, node_id, version, kind, data) VALUES (?1, ?2, ?3, ?4, ?5)";
constexpr char kInsertAudit[] =
    "INSERT INTO candidate_audit (map_id, version, query_node, candidate_node, stage, outcome, "
    "reason, appearance_score, distance_m, variance_m, matches, inliers, thresholds, closure_id) "
    "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14)";
constexpr char kClosureState[] = "SELECT state FROM closures WHERE map_id = ?1 AND closure_id = ?2";
constexpr char kInsertClosure[] =
    "INSERT INTO closures (map_id, closure_id, query_node, matched_node, state, appearance_score, "
    "distance_m, matches, inliers, t_x, t_y, t_theta, covariance, method, created_version, "
    "detector, reason) "
    "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17)";
constexpr char kUpdateClosure[] =
    "UPDATE closures SET query_node = ?3, matched_node = ?4, state = ?5, appearance_score = ?6, "
    "distance_m = ?7, matches = ?8, inliers = ?9, t_x = ?10, t_y = ?11, t_theta = ?12, "
    "covariance = ?13, method = ?14, created_version = ?15, detector = ?16, reason = ?17 "
    "WHERE map_id = ?1 AND closure_id = ?2";
constexpr char kInsertTransition[] =
    "INSERT INTO closure_transitions (map_id, closure_id, from_state, to_state, version, actor, "
    "reason, at_micros, restoration_id) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9)";
constexpr char kUpsertPlanner[] =
    "INSERT OR REPLACE INTO planner_states (map_id, robot_id, seq, mode, distance_since_closure_m, "
    "target_node, since_target_chosen_m, pending_closure, pending_matched, pending_restore_to, "
    "pending_attempt, pending_max_attempts, pending_visit, pending_undo_x, pending_undo_y, "
    "pending_undo_theta) "
    "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16)";
constexpr char kDeletePlanner[] =
    "DELETE FROM planner_states WHERE map_id = ?1 AND robot_id = ?2 AND seq = ?3";
constexpr char kReplayJournal[] =
    "UPDATE journal SET response = ?4 WHERE map_id = ?1 AND robot_id = ?2 AND seq = ?3";
constexpr char kVersionExists[] = "SELECT 1 FROM map_versions WHERE map_id = ?1 AND version = ?2";
constexpr char kAbandonAfter[] =
    "UPDATE map_versions SET state = 'abandoned', abandoned_reason = ?3 "
    "WHERE map_id = ?1 AND version > ?2 AND state = 'active'";
constexpr char kInsertRestoration[] =
    "INSERT INTO restorations (map_id, closure_id, restored_version, forced_robot_id, forced_seq, "
    "actor, reason, replayed_inputs, new_head, at_micros) "
    "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10)";
constexpr char kInsertApproval[] =
    "INSERT INTO approvals (map_id, closure_id, robot_id, seq, matched_node, actor, reason, "
    "version, at_micros) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9)";
constexpr char kChangeClosureState[] =
    "UPDATE closures SET state = ?3, reason = ?4 WHERE map_id = ?1 AND closure_id = ?2";

absl::Status Annotate(const absl::Status& status, absl::string_view context) {
  if (status.ok()) return status;
  return absl::Status(status.code(), absl::StrCat(context, ": ", status.message()));
}

class BatchWriter {
 public:
  BatchWriter(Connection& db, MapId map) : db_(db), map_(map.value()) {}

  absl::Status Begin() {
    {
      LM_ASSIGN_OR_RETURN(StatementHandle exists, db_.Prepare(kMapExists));
      exists->BindInt64(1, map_);
      LM_ASSIGN_OR_RETURN(const bool found, exists->Step());
      if (!found) return absl::NotFoundError(absl::StrCat("map ", map_, " not found"));
    }
    LM_ASSIGN_OR_RETURN(StatementHandle next, db_.Prepare(kNextEdgeId));
    next->BindInt64(1, map_);
    LM_ASSIGN_OR_RETURN(const bool row, next->Step());
    if (!row) return absl::InternalError("no row from MAX(edge_id)");
    next_edge_id_ = next->Int64(0);
    return next->column_status();
  }

  absl::Status Write(const JournaledEdit& item) {
    const KeyframeEdit& edit = item.edit;
    if (item.restoration) {
      LM_RETURN_IF_ERROR(Annotate(
          WriteRestoration(*item.restoration),
          absl::StrCat("restoration to version ", item.restoration->restored_version.value())));
    }
    // A pure restoration (no input behind it) has no journal row.
    if ((!item.restoration && !item.approval) || !item.journal.robot_id.empty()) {
      if (item.replay) {
        LM_RETURN_IF_ERROR(Annotate(ReplayJournal(item.journal), "journal replay"));
      } else {
        LM_RETURN_IF_ERROR(Annotate(WriteJournal(item.journal), "journal"));
      }
      LM_RETURN_IF_ERROR(Annotate(WritePlanner(item.journal), "planner state"));
    }
    if (edit.version.id.valid()) {
      LM_RETURN_IF_ERROR(
          Annotate(WriteVersion(edit.version), absl::StrCat("version ", edit.version.id.value())));
    }
    const int64_t version = edit.version.id.value();
    if (edit.node.id.valid()) {
      LM_RETURN_IF_ERROR(
          Annotate(WriteNode(edit.node), absl::StrCat("node ", edit.node.id.value())));
    }
    for (const GraphEdge* edge : EdgesOf(edit)) {
      LM_RETURN_IF_ERROR(
          Annotate(WriteEdge(*edge, version),
                   absl::StrCat("edge ", edge->from.value(), " -> ", edge->to.value())));
    }
    for (const DescriptorRecord& descriptor : edit.descriptors) {
      LM_RETURN_IF_ERROR(Annotate(WriteDescriptor(descriptor, version),
                                  absl::StrCat("descriptor of node ", descriptor.node.value())));
    }
    for (const CandidateAudit& audit : edit.audit) {
      LM_RETURN_IF_ERROR(Annotate(WriteAudit(audit, edit.version.id),
                                  absl::StrCat("audit of candidate ", audit.candidate.value())));
    }
    for (const ClosureRecord* closure : ClosuresOf(edit)) {
      LM_RETURN_IF_ERROR(Annotate(WriteClosure(*closure, edit.version),
                                  absl::StrCat("closure ", closure->id.value())));
    }
    for (const ClosureStateChange& change : edit.closure_changes) {
      LM_RETURN_IF_ERROR(Annotate(
          ChangeClosure(change, edit.version.id, edit.version.created_micros, std::nullopt),
          absl::StrCat("state change of closure ", change.closure.value())));
    }
    for (const PoseUpdate& update : edit.pose_updates) {
      LM_RETURN_IF_ERROR(
          Annotate(WritePose(update.node, version, update.T_world_node, update.variance),
                   absl::StrCat("pose update of node ", update.node.value())));
    }
    if (item.approval) {
      LM_RETURN_IF_ERROR(
          Annotate(WriteApproval(*item.approval),
                   absl::StrCat("approval of closure ", item.approval->closure.value())));
    }
    return absl::OkStatus();
  }

 private:
  absl::Status WriteRestoration(const RestorationRecord& restoration) {
    {
      LM_ASSIGN_OR_RETURN(StatementHandle s, db_.Prepare(kVersionExists));
      s->BindInt64(1, map_);
      s->BindInt64(2, restoration.restored_version.value());
      LM_ASSIGN_OR_RETURN(const bool found, s->Step());
      if (!found) {
        return absl::NotFoundError(absl::StrCat("version ", restoration.restored_version.value(),
                                                " of map ", map_, " not found"));
      }
    }
    {
      LM_ASSIGN_OR_RETURN(StatementHandle s, db_.Prepare(kAbandonAfter));
      s->BindInt64(1, map_);
      s->BindInt64(2, restoration.restored_version.value());
      s->BindText(3, restoration.reason);
      LM_RETURN_IF_ERROR(s->Run());
    }
    int64_t restoration_id = 0;
    {
      LM_ASSIGN_OR_RETURN(StatementHandle s, db_.Prepare(kInsertRestoration));
      s->BindInt64(1, map_);
      s->BindInt64(2, restoration.closure.value());
      s->BindInt64(3, restoration.restored_version.value());
      s->BindText(4, restoration.forced_robot_id);
      s->BindInt64(5, restoration.forced_seq);
      s->BindText(6, restoration.actor);
      s->BindText(7, restoration.reason);
      s->BindInt64(8, restoration.replayed_inputs);
      s->BindOptionalInt64(9, restoration.new_head.valid()
                                  ? std::optional(restoration.new_head.value())
                                  : std::nullopt);
      s->BindInt64(10, restoration.at_micros);
      LM_RETURN_IF_ERROR(s->Run());
      restoration_id = sqlite3_last_insert_rowid(db_.raw());
    }
    const VersionId version =
        restoration.new_head.valid() ? restoration.new_head : restoration.restored_version;
    for (const ClosureStateChange& change : restoration.revocations) {
      LM_RETURN_IF_ERROR(
          Annotate(ChangeClosure(change, version, restoration.at_micros, restoration_id),
                   absl::StrCat("revocation of closure ", change.closure.value())));
    }
    return absl::OkStatus();
  }

  // Sets the closure's state and reason and records the transition (always,
  // even when the state does not change: the change was asked for).
  absl::Status ChangeClosure(const ClosureStateChange& change, VersionId version, int64_t at_micros,
                             std::optional<int64_t> restoration_id) {
    std::string old_state;
    {
      LM_ASSIGN_OR_RETURN(StatementHandle s, db_.Prepare(kClosureState));
      s->BindInt64(1, map_);
      s->BindInt64(2, change.closure.value());
      LM_ASSIGN_OR_RETURN(const bool found, s->Step());
      if (!found) {
        return absl::NotFoundError(
            absl::StrCat("closure ", change.closure.value(), " of map ", map_, " not found"));
      }
      old_state = s->Text(0);
      LM_RETURN_IF_ERROR(s->column_status());
    }
    const std::string new_state = ClosureStateName(change.to);
    {
      LM_ASSIGN_OR_RETURN(StatementHandle s, db_.Prepare(kChangeClosureState));
      s->BindInt64(1, map_);
      s->BindInt64(2, change.closure.value());
      s->BindText(3, new_state);
      s->BindText(4, change.reason);
      LM_RETURN_IF_ERROR(s->Run());
    }
    LM_ASSIGN_OR_RETURN(StatementHandle s, db_.Prepare(kInsertTransition));
    s->BindInt64(1, map_);
    s->BindInt64(2, change.closure.value());
    s->BindText(3, old_state);
    s->BindText(4, new_state);
    s->BindOptionalInt64(5, version.valid() ? std::optional(version.value()) : std::nullopt);
    s->BindText(6, change.actor);
    s->BindText(7, change.reason);
    s->BindInt64(8, at_micros);
    s->BindOptionalInt64(9, restoration_id);
    return s->Run();
  }

  absl::Status WriteApproval(const ApprovalRecord& approval) {
    LM_ASSIGN_OR_RETURN(StatementHandle s, db_.Prepare(kInsertApproval));
    s->BindInt64(1, map_);
    s->BindInt64(2, approval.closure.value());
    s->BindText(3, approval.robot_id);
    s->BindInt64(4, approval.seq);
    s->BindInt64(5, approval.matched.value());
    s->BindText(6, approval.actor);
    s->BindText(7, approval.reason);
    s->BindInt64(8, approval.version.value());
    s->BindInt64(9, approval.at_micros);
    return s->Run();
  }

  // The journal row keeps its input; only the response is replaced.
  absl::Status ReplayJournal(const JournalEntry& journal) {
    LM_ASSIGN_OR_RETURN(StatementHandle s, db_.Prepare(kReplayJournal));
    s->BindInt64(1, map_);
    s->BindText(2, journal.robot_id);
    s->BindInt64(3, journal.seq);
    s->BindBlob(4, journal.response);
    LM_RETURN_IF_ERROR(s->Run());
    if (sqlite3_changes(db_.raw()) == 0) {
      return absl::NotFoundError(absl::StrCat("no journal entry for robot \"", journal.robot_id,
                                              "\" seq ", journal.seq, " to replay"));
    }
    return absl::OkStatus();
  }

  absl::Status WriteJournal(const JournalEntry& journal) {
    LM_ASSIGN_OR_RETURN(StatementHandle s, db_.Prepare(kInsertJournal));
    s->BindInt64(1, map_);
    s->BindText(2, journal.robot_id);
    s->BindInt64(3, journal.seq);
    s->BindDouble(4, journal.stamp);
    s->BindBlob(5, journal.input);
    s->BindBlob(6, journal.response);
    return s->Run();
  }

  // The planner row follows its journal row: replaced with it, removed when
  // the new entry has none.
  absl::Status WritePlanner(const JournalEntry& journal) {
    if (!journal.planner) {
      LM_ASSIGN_OR_RETURN(StatementHandle s, db_.Prepare(kDeletePlanner));
      s->BindInt64(1, map_);
      s->BindText(2, journal.robot_id);
      s->BindInt64(3, journal.seq);
      return s->Run();
    }
    const PlannerState& planner = *journal.planner;
    LM_ASSIGN_OR_RETURN(StatementHandle s, db_.Prepare(kUpsertPlanner));
    s->BindInt64(1, map_);
    s->BindText(2, journal.robot_id);
    s->BindInt64(3, journal.seq);
    s->BindInt64(4, static_cast<int64_t>(planner.mode));
    s->BindDouble(5, planner.distance_since_closure_m);
    s->BindOptionalInt64(6, planner.target ? std::optional(planner.target->value()) : std::nullopt);
    s->BindDouble(7, planner.since_target_chosen_m);
    if (const std::optional<PendingValidation>& v = planner.validation) {
      s->BindInt64(8, v->closure.value());
      s->BindInt64(9, v->matched.value());
      s->BindInt64(10, v->restore_to.value());
      s->BindInt64(11, v->attempt);
      s->BindInt64(12, v->max_attempts);
      s->BindOptionalInt64(13, v->visit ? std::optional(v->visit->value()) : std::nullopt);
      s->BindDouble(14, v->undo_correction.x);
      s->BindDouble(15, v->undo_correction.y);
      s->BindDouble(16, v->undo_correction.theta);
    } else {
      for (int column = 8; column <= 16; ++column) s->BindNull(column);
    }
    return s->Run();
  }

  absl::Status WriteVersion(const VersionRecord& version) {
    LM_ASSIGN_OR_RETURN(StatementHandle s, db_.Prepare(kInsertVersion));
    s->BindInt64(1, map_);
    s->BindInt64(2, version.id.value());
    s->BindOptionalInt64(
        3, version.parent.valid() ? std::optional(version.parent.value()) : std::nullopt);
    s->BindText(4, version.cause);
    s->BindInt64(5, version.created_micros);
    return s->Run();
  }

  absl::Status WriteNode(const NodeRecord& node) {
    {
      LM_ASSIGN_OR_RETURN(StatementHandle s, db_.Prepare(kInsertNode));
      s->BindInt64(1, map_);
      s->BindInt64(2, node.id.value());
      s->BindInt64(3, node.created_version.value());
      s->BindText(4, node.robot_id);
      s->BindInt64(5, node.seq);
      s->BindDouble(6, node.stamp);
      s->BindDouble(7, node.T_odom_robot.x);
      s->BindDouble(8, node.T_odom_robot.y);
      s->BindDouble(9, node.T_odom_robot.theta);
      LM_RETURN_IF_ERROR(s->Run());
    }
    return WritePose(node.id, node.created_version.value(), node.T_world_node, node.variance);
  }

  absl::Status WritePose(NodeId node, int64_t version, const Pose2& T_world_node, double variance) {
    LM_ASSIGN_OR_RETURN(StatementHandle s, db_.Prepare(kUpsertPose));
    s->BindInt64(1, map_);
    s->BindInt64(2, node.value());
    s->BindInt64(3, version);
    s->BindDouble(4, T_world_node.x);
    s->BindDouble(5, T_world_node.y);
    s->BindDouble(6, T_world_node.theta);
    s->BindDouble(7, variance);
    return s->Run();
  }

  absl::Status WriteEdge(const GraphEdge& edge, int64_t version) {
    LM_ASSIGN_OR_RETURN(StatementHandle s, db_.Prepare(kInsertEdge));
    s->BindInt64(1, map_);
    s->BindInt64(2, next_edge_id_);
    s->BindInt64(3, edge.from.value());
    s->BindInt64(4, edge.to.value());
    s->BindText(5, EdgeKindText(edge.kind));
    s->BindDouble(6, edge.T_from_to.x);
    s->BindDouble(7, edge.T_from_to.y);
    s->BindDouble(8, edge.T_from_to.theta);
    s->BindDouble(9, edge.variance);
    s->BindDouble(10, edge.theta_sigma);
    s->BindInt64(11, version);
    // Bound without a copy: the bytes must outlive Run.
    const std::string information = edge.information ? EncodeInformation(*edge.information) : "";
    if (edge.information) {
      s->BindBlob(12, information);
    } else {
      s->BindNull(12);
    }
    LM_RETURN_IF_ERROR(s->Run());
    ++next_edge_id_;
    return absl::OkStatus();
  }

  absl::Status WriteDescriptor(const DescriptorRecord& descriptor, int64_t version) {
    LM_ASSIGN_OR_RETURN(StatementHandle s, db_.Prepare(kInsertDescriptor));
    s->BindInt64(1, map_);
    s->BindInt64(2, descriptor.node.value());
    s->BindInt64(3, version);
    s->BindText(4, DescriptorRecordKindName(descriptor.kind));
    s->BindBlob(5, descriptor.data);
    return s->Run();
  }

  absl::Status WriteAudit(const CandidateAudit& audit, VersionId version) {
    LM_ASSIGN_OR_RETURN(StatementHandle s, db_.Prepare(kInsertAudit));
    s->BindInt64(1, map_);
    s->BindOptionalInt64(2, version.valid() ? std::optional(version.value()) : std::nullopt);
    s->BindInt64(3, audit.query.value());
    s->BindInt64(4, audit.candidate.value());
    s->BindText(5, AuditStageName(audit.stage));
    s->BindText(6, AuditOutcomeName(audit.outcome));
    s->BindText(7, audit.reason);
    s->BindDouble(8, audit.appearance_score);
    s->BindDouble(9, audit.distance_m);
    s->BindDouble(10, audit.variance_m);
    s->BindInt64(11, audit.matches);
    s->BindInt64(12, audit.inliers);
    // Bound text is not copied (SQLITE_STATIC): it must outlive Run().
    const std::string thresholds = EncodeThresholdsJson(audit.thresholds);
    s->BindText(13, thresholds);
    s->BindOptionalInt64(14, audit.closure ? std::optional(audit.closure->value()) : std::nullopt);
    return s->Run();
  }

  absl::Status WriteClosure(const ClosureRecord& closure, const VersionRecord& version) {
    std::optional<std::string> old_state;
    {
      LM_ASSIGN_OR_RETURN(StatementHandle s, db_.Prepare(kClosureState));
      s->BindInt64(1, map_);
      s->BindInt64(2, closure.id.value());
      LM_ASSIGN_OR_RETURN(const bool found, s->Step());
      if (found) {
        old_state = s->Text(0);
        LM_RETURN_IF_ERROR(s->column_status());
      }
    }
    // Bound text is not copied (SQLITE_STATIC): these outlive both statements.
    const std::string covariance = EncodeCovariance(closure.evidence.covariance);
    const std::string method = PoseMethodText(closure.evidence);
    const std::string detector = ClosureDetectorText(closure);
    {
      LM_ASSIGN_OR_RETURN(StatementHandle s,
                          db_.Prepare(old_state ? kUpdateClosure : kInsertClosure));
      const ClosureEvidence& evidence = closure.evidence;
      s->BindInt64(1, map_);
      s->BindInt64(2, closure.id.value());
      s->BindInt64(3, closure.query.value());
      s->BindInt64(4, closure.matched.value());
      s->BindText(5, ClosureStateName(closure.state));
      s->BindDouble(6, evidence.appearance_score);
      s->BindDouble(7, evidence.distance_m);
      s->BindInt64(8, evidence.matches);
      s->BindInt64(9, evidence.inliers);
      s->BindDouble(10, evidence.T_matched_query.x);
      s->BindDouble(11, evidence.T_matched_query.y);
      s->BindDouble(12, evidence.T_matched_query.theta);
      s->BindBlob(13, covariance);
      s->BindText(14, method);
      s->BindInt64(15, closure.created_version.value());
      s->BindText(16, detector);
      s->BindText(17, closure.reason);
      LM_RETURN_IF_ERROR(s->Run());
    }
    const std::string new_state = ClosureStateName(closure.state);
    if (old_state == new_state) return absl::OkStatus();
    LM_ASSIGN_OR_RETURN(StatementHandle s, db_.Prepare(kInsertTransition));
    s->BindInt64(1, map_);
    s->BindInt64(2, closure.id.value());
    if (old_state) {
      s->BindText(3, *old_state);
    } else {
      s->BindNull(3);
    }
    s->BindText(4, new_state);
    s->BindInt64(5, version.id.value());
    s->BindText(6, detector);
    s->BindText(7, closure.reason);
    s->BindInt64(8, version.created_micros);
    s->BindNull(9);
    return s->Run();
  }

  Connection& db_;
  const int64_t map_;
  int64_t next_edge_id_ = 0;
};

}  // namespace

absl::Status WriteBatch(Connection& db, MapId map, std::span<const JournaledEdit> batch) {
  BatchWriter writer(db, map);
  LM_RETURN_IF_ERROR(writer.Begin());
  for (size_t i = 0; i < batch.size(); ++i) {
    LM_RETURN_IF_ERROR(
        Annotate(writer.Write(batch[i]), storage_internal::DescribeItem(map, i, batch[i].journal)));
  }
  return absl::OkStatus();
}

}  // namespace loopmap::sqlite_internal
