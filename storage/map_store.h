// MapStore: durable storage of maps behind a small interface.
//
// The interface speaks only loopmap's own records (core/map_edit.h), never SQL,
// so a PostgreSQL backend can sit behind it. Guarantees:
//  - Commit() applies every item of the batch in ONE transaction: after it
//    returns OK every item survives a crash (kill -9, power loss with fsync);
//    after it returns an error nothing of the batch is visible.
//  - Reads see only committed data.
// Thread-safety: implementations are safe to call from several threads; the
// server still keeps a single writer per map.
#ifndef LOOPMAP_STORAGE_MAP_STORE_H_
#define LOOPMAP_STORAGE_MAP_STORE_H_

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "base/strong_id.h"
#include "core/graph/pose_graph.h"
#include "core/map_edit.h"
#include "core/planning/planner_state.h"

namespace loopmap {

struct MapRecord {
  MapId id;
  std::string name;
  int64_t created_micros = 0;
  std::string options;  // Engine options chosen for the map, as opaque text.
};

// One input as received, and the exact response that acknowledged it, so a
// duplicate gets the same ack and a rollback can replay the input.
struct JournalEntry {
  std::string robot_id;
  int64_t seq = 0;
  double stamp = 0.0;
  std::string input;     // Opaque bytes (the server's serialized request).
  std::string response;  // Opaque bytes (the server's serialized ack).
  // The robot's planner after this input, kept beside the ack (a replay
  // replaces both). Absent in rows written before schema version 4. A
  // pending validation's pre_commit_edges and rings are not kept: they
  // follow from its restoration point.
  std::optional<PlannerState> planner;
};

struct JournaledEdit {
  JournalEntry journal;
  KeyframeEdit edit;
  // Applied before `edit`, in the same transaction: abandons every version
  // after the restoration point, records the revocations (closure state
  // changes with their transitions) and the restorations row.
  // Semantics shared by every store: only versions still active are abandoned
  // (earlier abandoned ones keep their reason); restored_version must exist
  // and every revoked closure too (NOT_FOUND naming it); each revocation sets
  // the closure's state and reason and records a transition (even when the
  // state does not change) at version new_head, or restored_version when
  // new_head is invalid, at at_micros. With an empty journal.robot_id the item
  // writes no journal row (a pure restoration; its edit may be empty).
  std::optional<RestorationRecord> restoration;
  // A replay of an input already in the journal (after a restoration): the
  // journal row keeps its input and gets this response; nothing is inserted.
  // NOT_FOUND (and nothing of the batch stored) when there is no such row.
  bool replay = false;
  // An operator's approval (no input behind it): the item writes no journal
  // row; its edit holds the approval's version and closure change only, and
  // the approvals row is written after them. Exclusive with `restoration`
  // and `replay` (INVALID_ARGUMENT).
  std::optional<ApprovalRecord> approval;
};

// A node as read back at some version.
struct StoredNode {
  NodeRecord record;  // T_world_node and variance are those at the version read.
};

struct StoredEdge {
  int64_t edge_id = 0;
  GraphEdge edge;
  VersionId created_version;
};

// Everything needed to rebuild a map's in-memory state at its head.
struct LoadedMap {
  MapRecord map;
  VersionId head;                 // Invalid when the map has no versions yet.
  std::vector<NodeRecord> nodes;  // By id; poses and variances at head.
  std::vector<StoredEdge> edges;
  std::vector<DescriptorRecord> descriptors;
  std::vector<ClosureRecord> closures;
  // Highest acked sequence number per robot.
  std::vector<std::pair<std::string, int64_t>> last_seq;
  // The highest version ever written, abandoned ones included: new versions
  // are numbered after it. Invalid when the map has no versions.
  VersionId last_version;
};

struct GraphPageRequest {
  VersionId version;                  // Invalid means head.
  std::optional<NodeId> after_node;   // Nodes with id > after_node; unset: from the first.
  std::optional<int64_t> after_edge;  // Edges with edge_id > after_edge; unset: from the first.
  bool with_edges = true;             // False: nodes only (no edges, more_edges false).
  int limit = 1000;                   // Max nodes and max edges in the page.
};

struct GraphPage {
  VersionId version;  // The version actually read.
  std::vector<NodeRecord> nodes;
  std::vector<StoredEdge> edges;
  bool more_nodes = false;
  bool more_edges = false;
};

// One change of a closure's state, as recorded (who, when, why).
struct ClosureTransition {
  std::optional<ClosureState> from;  // Absent when the closure was created.
  ClosureState to = ClosureState::kAccepted;
  VersionId version;  // Of the edit that made the change.
  std::string actor;  // The detector, "validator", "restoration" or "operator:NAME".
  std::string reason;
  int64_t at_micros = 0;
};

struct ClosureDetail {
  ClosureRecord closure;
  std::vector<CandidateAudit> audit;           // Every candidate considered for its query node.
  std::vector<ClosureTransition> transitions;  // Oldest first.
};

class MapStore {
 public:
  virtual ~MapStore() = default;

  // ALREADY_EXISTS when the name is taken; INVALID_ARGUMENT for an empty name.
  virtual absl::StatusOr<MapRecord> CreateMap(const std::string& name,
                                              const std::string& options) = 0;
  virtual absl::StatusOr<std::vector<MapRecord>> ListMaps() = 0;
  // Removes the map and everything of it (nodes, edges, descriptors,
  // closures with their transitions and audit, versions, journal,
  // restorations, approvals, planner states) in ONE transaction: afterwards
  // its name is free and nothing of it is readable. NOT_FOUND for an unknown
  // map. The caller must have stopped the map's writer.
  virtual absl::Status DeleteMap(MapId map) = 0;
  // NOT_FOUND names the map.
  virtual absl::StatusOr<MapRecord> GetMap(const std::string& name) = 0;

  // Persists a batch of processed inputs atomically (group commit).
  virtual absl::Status Commit(MapId map, std::span<const JournaledEdit> batch) = 0;

  virtual absl::StatusOr<LoadedMap> LoadMap(MapId map) = 0;
  // The stored journal entry for (robot, seq), or nullopt.
  virtual absl::StatusOr<std::optional<JournalEntry>> FindJournal(MapId map,
                                                                  const std::string& robot_id,
                                                                  int64_t seq) = 0;

  // NOT_FOUND for a version that does not exist in the map.
  virtual absl::StatusOr<GraphPage> ReadGraph(MapId map, const GraphPageRequest& request) = 0;
  virtual absl::StatusOr<std::vector<VersionRecord>> ListVersions(MapId map) = 0;
  virtual absl::StatusOr<std::vector<ClosureRecord>> ListClosures(MapId map) = 0;
  // NOT_FOUND names the closure.
  virtual absl::StatusOr<ClosureDetail> GetClosure(MapId map, ClosureId id) = 0;
  // Every restoration of the map, oldest first; revocations carry the closure
  // ids and reasons (from closure_transitions is fine). Revocations come back
  // in the order committed, with closure, to, actor and reason as given.
  // KeyframeEdit::closure_changes are not restorations and are not listed.
  virtual absl::StatusOr<std::vector<RestorationRecord>> ListRestorations(MapId map) = 0;
  // Every approval of the map, oldest first, as committed.
  virtual absl::StatusOr<std::vector<ApprovalRecord>> ListApprovals(MapId map) = 0;
};

}  // namespace loopmap

#endif  // LOOPMAP_STORAGE_MAP_STORE_H_
