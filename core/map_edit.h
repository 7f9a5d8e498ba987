// The records of a map and the edit one processed input makes to them.
//
// The engine (core/engine/map_engine.h) turns (state, input) into a
// KeyframeEdit without touching any storage and applies it to its in-memory
// state; the server persists the batch's edits in one transaction and acks
// only after the commit. Every type here is a plain value with no
// thread-safety of its own.
#ifndef LOOPMAP_CORE_MAP_EDIT_H_
#define LOOPMAP_CORE_MAP_EDIT_H_

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "base/strong_id.h"
#include "core/graph/pose_graph.h"
#include "core/types.h"

namespace loopmap {

// One keyframe turned into a node.
struct NodeRecord {
  NodeId id;
  std::string robot_id;
  int64_t seq = 0;        // The client's sequence number for this keyframe.
  double stamp = 0.0;     // Client timestamp, seconds.
  Pose2 T_odom_robot;     // Raw odometry pose as sent; the motion is derived from it.
  Pose2 T_world_node;     // Estimate when created (later estimates are PoseUpdates).
  double variance = 0.0;  // Metres, see GraphNode::variance.
  VersionId created_version;
};

// A descriptor persisted with its node so the index can be rebuilt at start.
struct DescriptorRecord {
  NodeId node;
  std::string kind;  // "haar", "orb", "raw", "bow", "depth", "scan".
  std::string data;  // Encoded by the descriptor's own codec.
};

enum class ClosureState {
  kCandidate = 1,
  kRejected = 2,
  kPending = 3,
  kAccepted = 4,
  kRevoked = 5
};
const char* ClosureStateName(ClosureState state);

// Scores and geometry behind one closure decision.
struct ClosureEvidence {
  double appearance_score = 0.0;       // Haar score, lower is better.
  double distance_m = 0.0;             // Candidate to the robot's pre-closure estimate.
  int matches = 0;                     // Descriptor matches after the ratio test.
  int inliers = 0;                     // Geometrically consistent matches.
  Pose2 T_matched_query;               // The constraint added to the graph.
  std::array<double, 9> covariance{};  // Row-major 3x3 over (x, y, theta).
  std::string method;                  // How T_matched_query was recovered.
};

struct ClosureRecord {
  ClosureId id;
  NodeId query;    // The new node.
  NodeId matched;  // The revisited node.
  ClosureState state = ClosureState::kAccepted;
  ClosureEvidence evidence;
  VersionId created_version;
  std::string detector;  // e.g. "rank_based/haar".
  std::string reason;
};

// One candidate the detector considered, with the numbers and thresholds in force.
struct CandidateAudit {
  NodeId query;
  NodeId candidate;
  std::string stage;    // Where it ended: "retrieval", "gate", "verification", "selection".
  std::string outcome;  // "rejected", "accepted", "pending", "not_selected".
  std::string reason;   // e.g. "12 inliers < 20".
  double appearance_score = 0.0;
  double distance_m = 0.0;
  double variance_m = 0.0;
  int matches = 0;
  int inliers = 0;
  std::string thresholds;  // JSON object of the thresholds used.
  std::optional<ClosureId> closure;
};

struct PoseUpdate {
  NodeId node;
  Pose2 T_world_node;
  double variance = 0.0;
};

struct VersionRecord {
  VersionId id;
  VersionId parent;  // Invalid for the first version.
  std::string cause;
  int64_t created_micros = 0;
  // Set by a restoration (paper §5.3): the version is kept for audit but is
  // no longer part of the map's history.
  bool abandoned = false;
  std::string abandoned_reason;
};

// A change of an existing closure's state (pending -> accepted by the
// validator, pending/accepted -> revoked by a restoration or an operator).
struct ClosureStateChange {
  ClosureId closure;
  ClosureState to = ClosureState::kAccepted;
  std::string actor;   // "validator", "restoration", "operator:<id>".
  std::string reason;  // Recorded as the closure's reason and in its transition.
};

// A restoration (paper §5.3): every version after `restored_version` is
// abandoned, the input that made `closure` is forced to "no loop closure",
// and the inputs after the restoration point are replayed (the replayed edits
// follow in the same batch). Stored in the restorations table, which is also
// how the forced inputs are known again after a restart.
struct RestorationRecord {
  ClosureId closure;            // The invalidated closure.
  VersionId restored_version;   // The restoration point.
  std::string forced_robot_id;  // The input forced to "no loop closure".
  int64_t forced_seq = 0;
  std::vector<ClosureStateChange> revocations;  // `closure` first.
  std::string actor;
  std::string reason;
  int replayed_inputs = 0;
  VersionId new_head;  // The head after the replay (in the same batch).
  int64_t at_micros = 0;
};

// A loop closed by a keyframe besides its main closure: the closure record
// and its loop edge (matched -> query).
struct AdditionalLoop {
  ClosureRecord closure;
  GraphEdge edge;
};

// Everything one processed keyframe changes. Applied atomically or not at all.
struct KeyframeEdit {
  VersionRecord version;
  NodeRecord node;
  std::optional<GraphEdge> odometry_edge;  // Absent for a robot's first node.
  std::vector<DescriptorRecord> descriptors;
  std::vector<CandidateAudit> audit;
  std::optional<ClosureRecord> closure;
  std::optional<GraphEdge> loop_edge;
  // Further loops the keyframe closed at once (a robot proposing several,
  // ProposedLoopOptions::max_accepted_per_keyframe), closure ids following
  // `closure`'s. Only beside an accepted `closure`: the ack reports that one.
  std::vector<AdditionalLoop> additional_loops;
  std::vector<PoseUpdate> pose_updates;  // From relaxation; includes the new node if corrected.
  // State changes of earlier closures this input caused (validation).
  std::vector<ClosureStateChange> closure_changes;
};

// The edit's graph edges in the order they are stored and applied: odometry,
// loop, additional loops.
std::vector<const GraphEdge*> EdgesOf(const KeyframeEdit& edit);
// Its new closure records: `closure`, then the additional loops'.
std::vector<const ClosureRecord*> ClosuresOf(const KeyframeEdit& edit);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_MAP_EDIT_H_
