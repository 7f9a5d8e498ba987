#include "storage/sqlite/sqlite_map_reader.h"

#include "absl/strings/str_cat.h"
#include "base/status_macros.h"
#include "storage/audit_thresholds_json.h"
#include "storage/sqlite/record_codec.h"

namespace loopmap::sqlite_internal {
namespace {

// clang-format off
// Visibility of a row stamped `alias.column` under parameters ?1 = map,
// ?2 = version read, ?3 = include_abandoned.
#define LM_VISIBLE(alias, column)                                            \
  alias "." column " <= ?2 AND (?3 OR NOT EXISTS ("                          \
  "SELECT 1 FROM map_versions AS a WHERE a.map_id = ?1 "                     \
  "AND a.version = " alias "." column " AND a.state = 'abandoned'))"

constexpr char kSelectMaps[] =
    "SELECT map_id, name, created_micros, options FROM maps ORDER BY map_id";
constexpr char kSelectMapByName[] =
    "SELECT map_id, name, created_micros, options FROM maps WHERE name = ?1";
constexpr char kSelectMapById[] =
    "SELECT map_id, name, created_micros, options FROM maps WHERE map_id = ?1";
constexpr char kSelectHead[] =
    "SELECT MAX(version) FROM map_versions WHERE map_id = ?1 AND state = 'active'";
constexpr char kSelectVersionState[] =
    "SELECT state = 'abandoned' FROM map_versions WHERE map_id = ?1 AND version = ?2";
constexpr char kAnyAbandoned[] =
    "SELECT EXISTS (SELECT 1 FROM map_versions WHERE map_id = ?1 AND state = 'abandoned')";
// Each visible node with its latest visible pose (walks node_poses' primary
// key backwards from ?2 and stops at the first visible row).
constexpr char kSelectNodes[] =
    "SELECT n.node_id, n.created_version, n.robot_id, n.seq, n.stamp, "
    "       n.odom_x, n.odom_y, n.odom_theta, p.x, p.y, p.theta, p.variance "
    "FROM nodes AS n "
    "LEFT JOIN node_poses AS p "
    "  ON p.map_id = n.map_id AND p.node_id = n.node_id AND p.version = ("
    "    SELECT q.version FROM node_poses AS q "
    "    WHERE q.map_id = ?1 AND q.node_id = n.node_id AND " LM_VISIBLE("q", "version")
    "    ORDER BY q.version DESC LIMIT 1) "
    "WHERE n.map_id = ?1 AND n.node_id > ?4 AND " LM_VISIBLE("n", "created_version")
    " ORDER BY n.node_id, n.created_version LIMIT ?5";
constexpr char kSelectEdges[] =
    "SELECT e.edge_id, e.from_node, e.to_node, e.kind, e.x, e.y, e.theta, e.variance, "
    "       e.theta_sigma, e.created_version, e.information "
    "FROM edges AS e "
    "WHERE e.map_id = ?1 AND e.edge_id > ?4 AND " LM_VISIBLE("e", "created_version")
    " ORDER BY e.edge_id LIMIT ?5";
constexpr char kSelectDescriptors[] =
    "SELECT d.node_id, d.kind, d.data FROM descriptors AS d "
    "WHERE d.map_id = ?1 AND " LM_VISIBLE("d", "version")
    " ORDER BY d.node_id, d.descriptor_id";
#undef LM_VISIBLE
// clang-format on

#define LM_CLOSURE_COLUMNS                                                                      \
  "SELECT closure_id, query_node, matched_node, state, appearance_score, distance_m, matches, " \
  "inliers, t_x, t_y, t_theta, covariance, method, created_version, detector, reason "          \
  "FROM closures "
constexpr char kSelectClosures[] = LM_CLOSURE_COLUMNS "WHERE map_id = ?1 ORDER BY closure_id";
constexpr char kSelectClosure[] = LM_CLOSURE_COLUMNS "WHERE map_id = ?1 AND closure_id = ?2";
#undef LM_CLOSURE_COLUMNS

constexpr char kSelectAudit[] =
    "SELECT query_node, candidate_node, stage, outcome, reason, appearance_score, distance_m, "
    "variance_m, matches, inliers, thresholds, closure_id FROM candidate_audit "
    "WHERE map_id = ?1 AND query_node = ?2 ORDER BY audit_id";
constexpr char kSelectVersions[] =
    "SELECT version, parent, cause, created_micros, state, abandoned_reason FROM map_versions "
    "WHERE map_id = ?1 ORDER BY version";
constexpr char kSelectLastVersion[] = "SELECT MAX(version) FROM map_versions WHERE map_id = ?1";
constexpr char kSelectRestorations[] =
    "SELECT restoration_id, closure_id, restored_version, forced_robot_id, forced_seq, actor, "
    "reason, replayed_inputs, new_head, at_micros FROM restorations WHERE map_id = ?1 "
    "ORDER BY restoration_id";
constexpr char kSelectApprovals[] =
    "SELECT approval_id, closure_id, robot_id, seq, matched_node, actor, reason, version, "
    "at_micros FROM approvals WHERE map_id = ?1 ORDER BY approval_id";
constexpr char kSelectRevocations[] =
    "SELECT closure_id, to_state, actor, reason FROM closure_transitions "
    "WHERE map_id = ?1 AND restoration_id = ?2 ORDER BY transition_id";
constexpr char kSelectJournal[] =
    "SELECT robot_id, seq, stamp, input, response FROM journal "
    "WHERE map_id = ?1 AND robot_id = ?2 AND seq = ?3";
constexpr char kSelectPlanner[] =
    "SELECT mode, distance_since_closure_m, target_node, since_target_chosen_m, pending_closure, "
    "pending_matched, pending_restore_to, pending_attempt, pending_max_attempts, pending_visit, "
    "pending_undo_x, pending_undo_y, pending_undo_theta FROM planner_states "
    "WHERE map_id = ?1 AND robot_id = ?2 AND seq = ?3";
constexpr char kSelectLastSeq[] =
    "SELECT robot_id, MAX(seq) FROM journal WHERE map_id = ?1 GROUP BY robot_id "
    "ORDER BY robot_id";

absl::Status RowError(const absl::Status& status, MapId map, absl::string_view row) {
  return absl::DataLossError(absl::StrCat("map ", map.value(), " ", row, ": ", status.message()));
}

absl::StatusOr<std::vector<MapRecord>> ReadMapRows(Statement& s) {
  std::vector<MapRecord> maps;
  while (true) {
    LM_ASSIGN_OR_RETURN(const bool row, s.Step());
    if (!row) break;
    MapRecord map;
    map.id = MapId(s.Int64(0));
    map.name = s.Text(1);
    map.created_micros = s.Int64(2);
    map.options = s.Text(3);
    if (!s.column_status().ok()) return RowError(s.column_status(), map.id, "record");
    maps.push_back(std::move(map));
  }
  return maps;
}

void BindView(Statement& s, MapId map, const VersionView& view) {
  s.BindInt64(1, map.value());
  s.BindInt64(2, view.version.value());
  s.BindInt64(3, view.include_abandoned ? 1 : 0);
}

VersionId OptionalVersion(Statement& s, int column) {
  std::optional<int64_t> value = s.OptionalInt64(column);
  return value ? VersionId(*value) : VersionId();
}

}  // namespace

absl::StatusOr<std::vector<MapRecord>> ReadMaps(Connection& db) {
  LM_ASSIGN_OR_RETURN(StatementHandle s, db.Prepare(kSelectMaps));
  return ReadMapRows(*s);
}

absl::StatusOr<std::optional<MapRecord>> FindMapByName(Connection& db, const std::string& name) {
  LM_ASSIGN_OR_RETURN(StatementHandle s, db.Prepare(kSelectMapByName));
  s->BindText(1, name);
  LM_ASSIGN_OR_RETURN(std::vector<MapRecord> maps, ReadMapRows(*s));
  if (maps.empty()) return std::nullopt;
  return std::move(maps.front());
}

absl::StatusOr<MapRecord> ReadMap(Connection& db, MapId map) {
  LM_ASSIGN_OR_RETURN(StatementHandle s, db.Prepare(kSelectMapById));
  s->BindInt64(1, map.value());
  LM_ASSIGN_OR_RETURN(std::vector<MapRecord> maps, ReadMapRows(*s));
  if (maps.empty()) return absl::NotFoundError(absl::StrCat("map ", map.value(), " not found"));
  return std::move(maps.front());
}

absl::StatusOr<VersionView> ResolveVersion(Connection& db, MapId map, VersionId requested) {
  VersionView view;
  if (!requested.valid()) {
    LM_ASSIGN_OR_RETURN(StatementHandle s, db.Prepare(kSelectHead));
    s->BindInt64(1, map.value());
    LM_ASSIGN_OR_RETURN(const bool row, s->Step());
    if (row) view.version = OptionalVersion(*s, 0);
    if (!s->column_status().ok()) return RowError(s->column_status(), map, "head version");
  } else {
    LM_ASSIGN_OR_RETURN(StatementHandle s, db.Prepare(kSelectVersionState));
    s->BindInt64(1, map.value());
    s->BindInt64(2, requested.value());
    LM_ASSIGN_OR_RETURN(const bool row, s->Step());
    if (!row) {
      return absl::NotFoundError(
          absl::StrCat("version ", requested.value(), " of map ", map.value(), " not found"));
    }
    view.version = requested;
    view.include_abandoned = s->Int64(0) != 0;
    if (!s->column_status().ok()) return RowError(s->column_status(), map, "version state");
  }
  if (!view.include_abandoned) {
    // Without abandoned versions there is nothing to filter: skip the check.
    LM_ASSIGN_OR_RETURN(StatementHandle s, db.Prepare(kAnyAbandoned));
    s->BindInt64(1, map.value());
    LM_ASSIGN_OR_RETURN(const bool row, s->Step());
    view.include_abandoned = row && s->Int64(0) == 0;
    if (!s->column_status().ok()) return RowError(s->column_status(), map, "version states");
  }
  return view;
}

absl::Status ReadNodes(Connection& db, MapId map, const VersionView& view, int64_t after_node,
                       int64_t limit, std::vector<NodeRecord>* nodes) {
  if (!view.version.valid()) return absl::OkStatus();
  LM_ASSIGN_OR_RETURN(StatementHandle s, db.Prepare(kSelectNodes));
  BindView(*s, map, view);
  s->BindInt64(4, after_node);
  s->BindInt64(5, limit);
  while (true) {
    LM_ASSIGN_OR_RETURN(const bool row, s->Step());
    if (!row) break;
    NodeRecord node;
    node.id = NodeId(s->Int64(0));
    node.created_version = VersionId(s->Int64(1));
    node.robot_id = s->Text(2);
    node.seq = s->Int64(3);
    node.stamp = s->Double(4);
    node.T_odom_robot = {s->Double(5), s->Double(6), s->Double(7)};
    if (s->IsNull(8)) {
      return absl::DataLossError(absl::StrCat("map ", map.value(), " node ", node.id.value(),
                                              " has no pose at version ", view.version.value()));
    }
    node.T_world_node = {s->Double(8), s->Double(9), s->Double(10)};
    node.variance = s->Double(11);
    if (!s->column_status().ok()) {
      return RowError(s->column_status(), map, absl::StrCat("node ", node.id.value()));
    }
    nodes->push_back(std::move(node));
  }
  return absl::OkStatus();
}

absl::Status ReadEdges(Connection& db, MapId map, const VersionView& view, int64_t after_edge,
                       int64_t limit, std::vector<StoredEdge>* edges) {
  if (!view.version.valid()) return absl::OkStatus();
  LM_ASSIGN_OR_RETURN(StatementHandle s, db.Prepare(kSelectEdges));
  BindView(*s, map, view);
  s->BindInt64(4, after_edge);
  s->BindInt64(5, limit);
  while (true) {
    LM_ASSIGN_OR_RETURN(const bool row, s->Step());
    if (!row) break;
    StoredEdge stored;
    stored.edge_id = s->Int64(0);
    stored.edge.from = NodeId(s->Int64(1));
    stored.edge.to = NodeId(s->Int64(2));
    const std::string kind = s->Text(3);
    stored.edge.T_from_to = {s->Double(4), s->Double(5), s->Double(6)};
    stored.edge.variance = s->Double(7);
    stored.edge.theta_sigma = s->Double(8);
    stored.created_version = VersionId(s->Int64(9));
    const std::string row_name = absl::StrCat("edge ", stored.edge_id);
    if (!s->IsNull(10)) {
      const std::string information = s->Blob(10);
      stored.edge.information = DecodeInformation(information);
      if (!stored.edge.information) {
        return RowError(absl::DataLossError(absl::StrCat("information has ", information.size(),
                                                         " bytes, want 48")),
                        map, row_name);
      }
    }
    if (!s->column_status().ok()) return RowError(s->column_status(), map, row_name);
    std::optional<EdgeKind> parsed = ParseEdgeKind(kind);
    if (!parsed) {
      return RowError(absl::DataLossError(absl::StrCat("unknown kind \"", kind, "\"")), map,
                      row_name);
    }
    stored.edge.kind = *parsed;
    edges->push_back(std::move(stored));
  }
  return absl::OkStatus();
}

absl::Status ReadDescriptors(Connection& db, MapId map, const VersionView& view,
                             std::vector<DescriptorRecord>* descriptors) {
  if (!view.version.valid()) return absl::OkStatus();
  LM_ASSIGN_OR_RETURN(StatementHandle s, db.Prepare(kSelectDescriptors));
  BindView(*s, map, view);
  while (true) {
    LM_ASSIGN_OR_RETURN(const bool row, s->Step());
    if (!row) break;
    DescriptorRecord descriptor;
    descriptor.node = NodeId(s->Int64(0));
    const std::string kind = s->Text(1);
    descriptor.data = s->Blob(2);
    const std::string row_name = absl::StrCat("descriptor of node ", descriptor.node.value());
    if (!s->column_status().ok()) return RowError(s->column_status(), map, row_name);
    std::optional<DescriptorRecordKind> parsed = ParseDescriptorRecordKind(kind);
    if (!parsed) {
      return RowError(absl::DataLossError(absl::StrCat("unknown kind \"", kind, "\"")), map,
                      row_name);
    }
    descriptor.kind = *parsed;
    descriptors->push_back(std::move(descriptor));
  }
  return absl::OkStatus();
}

absl::StatusOr<std::vector<ClosureRecord>> ReadClosures(Connection& db, MapId map,
                                                        std::optional<ClosureId> only) {
  LM_ASSIGN_OR_RETURN(StatementHandle s, db.Prepare(only ? kSelectClosure : kSelectClosures));
  s->BindInt64(1, map.value());
  if (only) s->BindInt64(2, only->value());
  std::vector<ClosureRecord> closures;
  while (true) {
    LM_ASSIGN_OR_RETURN(const bool row, s->Step());
    if (!row) break;
    ClosureRecord closure;
    closure.id = ClosureId(s->Int64(0));
    closure.query = NodeId(s->Int64(1));
    closure.matched = NodeId(s->Int64(2));
    const std::string state = s->Text(3);
    ClosureEvidence& evidence = closure.evidence;
    evidence.appearance_score = s->Double(4);
    evidence.distance_m = s->Double(5);
    evidence.matches = static_cast<int>(s->Int64(6));
    evidence.inliers = static_cast<int>(s->Int64(7));
    evidence.T_matched_query = {s->Double(8), s->Double(9), s->Double(10)};
    const std::string covariance = s->Blob(11);
    const std::string method = s->Text(12);
    closure.created_version = VersionId(s->Int64(13));
    const std::string detector = s->Text(14);
    closure.reason = s->Text(15);
    const std::string row_name = absl::StrCat("closure ", closure.id.value());
    if (!s->column_status().ok()) return RowError(s->column_status(), map, row_name);
    std::optional<ClosureState> parsed_state = ParseClosureState(state);
    if (!parsed_state) {
      return RowError(absl::DataLossError(absl::StrCat("unknown state \"", state, "\"")), map,
                      row_name);
    }
    closure.state = *parsed_state;
    evidence.method = ParsePoseMethod(method, &evidence.method_detail);
    std::optional<ClosureDetector> parsed_detector = ParseClosureDetector(detector);
    if (!parsed_detector) {
      return RowError(absl::DataLossError(absl::StrCat("unknown detector \"", detector, "\"")), map,
                      row_name);
    }
    closure.detector = *parsed_detector;
    std::optional<std::array<double, 9>> parsed_covariance = DecodeCovariance(covariance);
    if (!parsed_covariance) {
      return RowError(absl::DataLossError(absl::StrCat("covariance has ", covariance.size(),
                                                       " bytes, expected 72")),
                      map, row_name);
    }
    evidence.covariance = *parsed_covariance;
    closures.push_back(std::move(closure));
  }
  return closures;
}

absl::StatusOr<std::vector<ClosureTransition>> ReadTransitions(Connection& db, MapId map,
                                                               ClosureId closure) {
  LM_ASSIGN_OR_RETURN(StatementHandle s,
                      db.Prepare("SELECT from_state, to_state, version, actor, reason, at_micros "
                                 "FROM closure_transitions WHERE map_id = ?1 AND closure_id = ?2 "
                                 "ORDER BY transition_id"));
  s->BindInt64(1, map.value());
  s->BindInt64(2, closure.value());
  std::vector<ClosureTransition> transitions;
  while (true) {
    LM_ASSIGN_OR_RETURN(const bool row, s->Step());
    if (!row) break;
    ClosureTransition t;
    const bool created = s->IsNull(0);
    const std::string from = created ? "" : s->Text(0);
    const std::string to = s->Text(1);
    if (std::optional<int64_t> version = s->OptionalInt64(2)) t.version = VersionId(*version);
    t.actor = s->Text(3);
    t.reason = s->Text(4);
    t.at_micros = s->Int64(5);
    const std::string row_name = absl::StrCat("transition of closure ", closure.value());
    if (!s->column_status().ok()) return RowError(s->column_status(), map, row_name);
    std::optional<ClosureState> parsed_to = ParseClosureState(to);
    std::optional<ClosureState> parsed_from = created ? std::nullopt : ParseClosureState(from);
    if (!parsed_to || (!created && !parsed_from)) {
      return RowError(
          absl::DataLossError(absl::StrCat("unknown state \"", from, "\" or \"", to, "\"")), map,
          row_name);
    }
    t.from = parsed_from;
    t.to = *parsed_to;
    transitions.push_back(std::move(t));
  }
  return transitions;
}

absl::StatusOr<std::vector<CandidateAudit>> ReadAudit(Connection& db, MapId map, NodeId query) {
  LM_ASSIGN_OR_RETURN(StatementHandle s, db.Prepare(kSelectAudit));
  s->BindInt64(1, map.value());
  s->BindInt64(2, query.value());
  std::vector<CandidateAudit> audit;
  while (true) {
    LM_ASSIGN_OR_RETURN(const bool row, s->Step());
    if (!row) break;
    CandidateAudit entry;
    entry.query = NodeId(s->Int64(0));
    entry.candidate = NodeId(s->Int64(1));
    const std::string stage = s->Text(2);
    const std::string outcome = s->Text(3);
    entry.reason = s->Text(4);
    entry.appearance_score = s->Double(5);
    entry.distance_m = s->Double(6);
    entry.variance_m = s->Double(7);
    entry.matches = static_cast<int>(s->Int64(8));
    entry.inliers = static_cast<int>(s->Int64(9));
    const std::string thresholds = s->Text(10);
    if (std::optional<int64_t> closure = s->OptionalInt64(11)) entry.closure = ClosureId(*closure);
    const std::string row_name =
        absl::StrCat("audit of node ", query.value(), " candidate ", entry.candidate.value());
    if (!s->column_status().ok()) return RowError(s->column_status(), map, row_name);
    std::optional<AuditStage> parsed_stage = ParseAuditStage(stage);
    std::optional<AuditOutcome> parsed_outcome = ParseAuditOutcome(outcome);
    if (!parsed_stage || !parsed_outcome) {
      return RowError(absl::DataLossError(absl::StrCat("unknown stage \"", stage,
                                                       "\" or outcome \"", outcome, "\"")),
                      map, row_name);
    }
    entry.stage = *parsed_stage;
    entry.outcome = *parsed_outcome;
    absl::StatusOr<std::vector<AuditThreshold>> parsed_thresholds =
        DecodeThresholdsJson(thresholds);
    if (!parsed_thresholds.ok()) return RowError(parsed_thresholds.status(), map, row_name);
    entry.thresholds = *std::move(parsed_thresholds);
    audit.push_back(std::move(entry));
  }
  return audit;
}

absl::StatusOr<std::vector<VersionRecord>> ReadVersions(Connection& db, MapId map) {
  LM_ASSIGN_OR_RETURN(StatementHandle s, db.Prepare(kSelectVersions));
  s->BindInt64(1, map.value());
  std::vector<VersionRecord> versions;
  while (true) {
    LM_ASSIGN_OR_RETURN(const bool row, s->Step());
    if (!row) break;
    VersionRecord version;
    version.id = VersionId(s->Int64(0));
    version.parent = OptionalVersion(*s, 1);
    version.cause = s->Text(2);
    version.created_micros = s->Int64(3);
    const std::string state = s->Text(4);
    if (!s->IsNull(5)) version.abandoned_reason = s->Text(5);
    const std::string row_name = absl::StrCat("version ", version.id.value());
    if (!s->column_status().ok()) return RowError(s->column_status(), map, row_name);
    if (state != "active" && state != "abandoned") {
      return RowError(absl::DataLossError(absl::StrCat("unknown state \"", state, "\"")), map,
                      row_name);
    }
    version.abandoned = state == "abandoned";
    versions.push_back(std::move(version));
  }
  return versions;
}

absl::StatusOr<VersionId> ReadLastVersion(Connection& db, MapId map) {
  LM_ASSIGN_OR_RETURN(StatementHandle s, db.Prepare(kSelectLastVersion));
  s->BindInt64(1, map.value());
  LM_ASSIGN_OR_RETURN(const bool row, s->Step());
  if (!row) return VersionId();
  const VersionId last = OptionalVersion(*s, 0);
  if (!s->column_status().ok()) return RowError(s->column_status(), map, "last version");
  return last;
}

absl::StatusOr<std::vector<ApprovalRecord>> ReadApprovals(Connection& db, MapId map) {
  std::vector<ApprovalRecord> approvals;
  LM_ASSIGN_OR_RETURN(StatementHandle s, db.Prepare(kSelectApprovals));
  s->BindInt64(1, map.value());
  while (true) {
    LM_ASSIGN_OR_RETURN(const bool row, s->Step());
    if (!row) break;
    ApprovalRecord& approval = approvals.emplace_back();
    approval.closure = ClosureId(s->Int64(1));
    approval.robot_id = s->Text(2);
    approval.seq = s->Int64(3);
    approval.matched = NodeId(s->Int64(4));
    approval.actor = s->Text(5);
    approval.reason = s->Text(6);
    approval.version = VersionId(s->Int64(7));
    approval.at_micros = s->Int64(8);
    if (!s->column_status().ok()) {
      return RowError(s->column_status(), map, absl::StrCat("approval ", s->Int64(0)));
    }
  }
  return approvals;
}

absl::StatusOr<std::vector<RestorationRecord>> ReadRestorations(Connection& db, MapId map) {
  std::vector<RestorationRecord> restorations;
  std::vector<int64_t> ids;
  {
    LM_ASSIGN_OR_RETURN(StatementHandle s, db.Prepare(kSelectRestorations));
    s->BindInt64(1, map.value());
    while (true) {
      LM_ASSIGN_OR_RETURN(const bool row, s->Step());
      if (!row) break;
      RestorationRecord restoration;
      const int64_t id = s->Int64(0);
      restoration.closure = ClosureId(s->Int64(1));
      restoration.restored_version = VersionId(s->Int64(2));
      restoration.forced_robot_id = s->Text(3);
      restoration.forced_seq = s->Int64(4);
      restoration.actor = s->Text(5);
      restoration.reason = s->Text(6);
      restoration.replayed_inputs = static_cast<int>(s->Int64(7));
      restoration.new_head = OptionalVersion(*s, 8);
      restoration.at_micros = s->Int64(9);
      if (!s->column_status().ok()) {
        return RowError(s->column_status(), map, absl::StrCat("restoration ", id));
      }
      ids.push_back(id);
      restorations.push_back(std::move(restoration));
    }
  }
  for (size_t i = 0; i < ids.size(); ++i) {
    LM_ASSIGN_OR_RETURN(StatementHandle s, db.Prepare(kSelectRevocations));
    s->BindInt64(1, map.value());
    s->BindInt64(2, ids[i]);
    while (true) {
      LM_ASSIGN_OR_RETURN(const bool row, s->Step());
      if (!row) break;
      ClosureStateChange change;
      change.closure = ClosureId(s->Int64(0));
      const std::string state = s->Text(1);
      change.actor = s->Text(2);
      change.reason = s->Text(3);
      const std::string row_name =
          absl::StrCat("restoration ", ids[i], " revocation of closure ", change.closure.value());
      if (!s->column_status().ok()) return RowError(s->column_status(), map, row_name);
      std::optional<ClosureState> parsed = ParseClosureState(state);
      if (!parsed) {
        return RowError(absl::DataLossError(absl::StrCat("unknown state \"", state, "\"")), map,
                        row_name);
      }
      change.to = *parsed;
      restorations[i].revocations.push_back(std::move(change));
    }
  }
  return restorations;
}

namespace {

absl::StatusOr<std::optional<PlannerState>> ReadPlanner(Connection& db, MapId map,
                                                        const std::string& robot_id, int64_t seq,
                                                        const std::string& journal_row) {
  LM_ASSIGN_OR_RETURN(StatementHandle s, db.Prepare(kSelectPlanner));
  s->BindInt64(1, map.value());
  s->BindText(2, robot_id);
  s->BindInt64(3, seq);
  LM_ASSIGN_OR_RETURN(const bool row, s->Step());
  if (!row) return std::nullopt;
  PlannerState planner;
  const int64_t mode = s->Int64(0);
  planner.distance_since_closure_m = s->Double(1);
  if (std::optional<int64_t> target = s->OptionalInt64(2)) planner.target = NodeId(*target);
  planner.since_target_chosen_m = s->Double(3);
  if (std::optional<int64_t> closure = s->OptionalInt64(4)) {
    PendingValidation& v = planner.validation.emplace();
    v.closure = ClosureId(*closure);
    v.matched = NodeId(s->Int64(5));
    v.restore_to = VersionId(s->Int64(6));
    v.attempt = static_cast<int>(s->Int64(7));
    v.max_attempts = static_cast<int>(s->Int64(8));
    if (std::optional<int64_t> visit = s->OptionalInt64(9)) v.visit = NodeId(*visit);
    v.undo_correction = {s->Double(10), s->Double(11), s->Double(12)};
  }
  const std::string row_name = absl::StrCat("planner state of the ", journal_row);
  if (!s->column_status().ok()) return RowError(s->column_status(), map, row_name);
  if (mode < 1 || mode > 3) {
    return RowError(absl::DataLossError(absl::StrCat("unknown mode ", mode)), map, row_name);
  }
  planner.mode = static_cast<PlannerMode>(mode);
  return planner;
}

}  // namespace

absl::StatusOr<std::optional<JournalEntry>> ReadJournal(Connection& db, MapId map,
                                                        const std::string& robot_id, int64_t seq) {
  LM_ASSIGN_OR_RETURN(StatementHandle s, db.Prepare(kSelectJournal));
  s->BindInt64(1, map.value());
  s->BindText(2, robot_id);
  s->BindInt64(3, seq);
  LM_ASSIGN_OR_RETURN(const bool row, s->Step());
  if (!row) return std::nullopt;
  JournalEntry entry;
  entry.robot_id = s->Text(0);
  entry.seq = s->Int64(1);
  entry.stamp = s->Double(2);
  entry.input = s->Blob(3);
  entry.response = s->Blob(4);
  const std::string row_name = absl::StrCat("journal entry of robot \"", robot_id, "\" seq ", seq);
  if (!s->column_status().ok()) return RowError(s->column_status(), map, row_name);
  LM_ASSIGN_OR_RETURN(entry.planner, ReadPlanner(db, map, robot_id, seq, row_name));
  return entry;
}

absl::StatusOr<std::vector<std::pair<std::string, int64_t>>> ReadLastSeq(Connection& db,
                                                                         MapId map) {
  LM_ASSIGN_OR_RETURN(StatementHandle s, db.Prepare(kSelectLastSeq));
  s->BindInt64(1, map.value());
  std::vector<std::pair<std::string, int64_t>> last_seq;
  while (true) {
    LM_ASSIGN_OR_RETURN(const bool row, s->Step());
    if (!row) break;
    std::string robot = s->Text(0);
    const int64_t seq = s->Int64(1);
    if (!s->column_status().ok()) return RowError(s->column_status(), map, "journal");
    last_seq.emplace_back(std::move(robot), seq);
  }
  return last_seq;
}

}  // namespace loopmap::sqlite_internal
