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
#include <variant>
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

// What a DescriptorRecord's data holds; each kind has its own codec.
enum class DescriptorRecordKind {
  kHaar = 1,   // HaarSignature (haar_signature.h).
  kOrb = 2,    // ImageFeatures (feature_codec.h).
  kRaw = 3,    // The client's own descriptor bytes, kept as sent.
  kBow = 4,    // Empty: marks a node that is in the BoW index.
  kDepth = 5,  // The panorama's depth row.
  kScan = 6,   // The laser scan (StoredScan).
};
const char* DescriptorRecordKindName(DescriptorRecordKind kind);

// A descriptor persisted with its node so the index can be rebuilt at start.
struct DescriptorRecord {
  NodeId node;
  DescriptorRecordKind kind = DescriptorRecordKind::kRaw;
  std::string data;  // Encoded by the kind's own codec.
};

enum class ClosureState {
  kCandidate = 1,
  kRejected = 2,
  kPending = 3,
  kAccepted = 4,
  kRevoked = 5
};
const char* ClosureStateName(ClosureState state);

// How a closure's relative pose was recovered.
enum class PoseMethod {
  kUnknown = 0,              // None this version names (method_detail: the text as stored).
  kPositionOnly = 1,         // The matched node's position, no rotation.
  kPanoramaColumnShift = 2,  // Position, heading from the panorama's column shift.
  kPanoramaDepth = 3,        // Umeyama on the panoramas' depth (method_detail: its reason).
  kBowPerspective = 4,       // Position, heading from the camera match.
  kScanIcp = 5,              // Point-to-line ICP of the two scans.
  kProposed = 6,             // The robot's own relative pose (method_detail: its source).
};

// Which detector made a closure.
enum class ClosureDetector {
  kRankBased = 1,  // Haar retrieval, ORB verification (rank_based_detector.h).
  kBow = 2,        // Camera BoW (bow_detector.h).
  kLaser = 3,      // Scan context + ICP (laser_detector.h).
  kProposed = 4,   // A robot's proposal (proposed_loop_gate.h).
};

// Scores and geometry behind one closure decision.
struct ClosureEvidence {
  double appearance_score = 0.0;             // Haar score, lower is better.
  double distance_m = 0.0;                   // Candidate to the robot's pre-closure estimate.
  int matches = 0;                           // Descriptor matches after the ratio test.
  int inliers = 0;                           // Geometrically consistent matches.
  Pose2 T_matched_query;                     // The constraint added to the graph.
  std::array<double, 9> covariance{};        // Row-major 3x3 over (x, y, theta).
  PoseMethod method = PoseMethod::kUnknown;  // How T_matched_query was recovered.
  // kPanoramaDepth: the registration's account; kProposed: the proposer
  // (source) the robot named; kUnknown: the method as a store spelled it.
  // Empty otherwise.
  std::string method_detail;
};
// The method's name alone ("position_only", "umeyama+panorama_depth",
// "proposed"; "" for kUnknown), and the text the store and the wire carry:
// the name, then for kPanoramaDepth ": <detail>", for kProposed ":<source>";
// for kUnknown the detail alone. Nothing decides on the method, so a text
// no version names is kept as it was rather than refused.
const char* PoseMethodName(PoseMethod method);
std::string PoseMethodText(const ClosureEvidence& evidence);

struct ClosureRecord {
  ClosureId id;
  NodeId query;    // The new node.
  NodeId matched;  // The revisited node.
  ClosureState state = ClosureState::kAccepted;
  ClosureEvidence evidence;
  VersionId created_version;
  ClosureDetector detector = ClosureDetector::kRankBased;
  std::string reason;
};
// "rank_based/haar+orb", "bow+perspective", "scan_context+plicp" or
// "proposed"; the text stored and sent adds "/<source>" to a proposal's (the
// source is the evidence's method_detail).
const char* ClosureDetectorName(ClosureDetector detector);
std::string ClosureDetectorText(const ClosureRecord& closure);

// Where an audited candidate's judgement ended.
enum class AuditStage {
  kRetrieval = 1,     // Appearance ranking.
  kGate = 2,          // The position / variance gate.
  kVerification = 3,  // Geometric verification (features, ICP).
  kSelection = 4,     // Among the verified: chosen or not.
  kBayes = 5,         // The Bayes filter's posterior.
  kBackend = 6,       // The back end's consistency check after the solve.
  kProposedGate = 7,  // A robot proposal's Mahalanobis gate.
};
const char* AuditStageName(AuditStage stage);

enum class AuditOutcome {
  kRejected = 1,
  kAccepted = 2,
  kPending = 3,      // Accepted as a pending closure (active validation).
  kNotSelected = 4,  // Passed, but another candidate was chosen.
  kProposed = 5,     // The Bayes filter proposes it to the detectors.
};
const char* AuditOutcomeName(AuditOutcome outcome);

// One threshold in force when a candidate was judged, named as in its options.
struct AuditThreshold {
  std::string name;
  std::variant<bool, int64_t, double> value;
  bool operator==(const AuditThreshold&) const = default;
};

// One candidate the detector considered, with the numbers and thresholds in force.
struct CandidateAudit {
  NodeId query;
  NodeId candidate;
  AuditStage stage = AuditStage::kRetrieval;
  AuditOutcome outcome = AuditOutcome::kRejected;
  std::string reason;  // e.g. "12 inliers < 20".
  double appearance_score = 0.0;
  double distance_m = 0.0;
  double variance_m = 0.0;
  int matches = 0;
  int inliers = 0;
  std::vector<AuditThreshold> thresholds;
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

// An operator's approval of a pending closure: the closure is accepted
// without waiting for the robot to validate it. Stored in the approvals
// table, which is also how a replay knows the decision again: the input that
// made the closure (robot, seq) is accepted at once whenever a replay closes
// it with the same matched node (a replay that closes it elsewhere, or not
// at all, has nothing to approve and the approval lapses).
struct ApprovalRecord {
  ClosureId closure;
  std::string robot_id;  // The input that made the closure.
  int64_t seq = 0;
  NodeId matched;
  std::string actor;  // "operator:<name>".
  std::string reason;
  VersionId version;  // The version the approval made.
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
  // Loop edges between earlier nodes that this input added: the metric pose
  // of a position-only closure it validated, registered again
  // (core/engine/closure_reregistration.h). The closure's record keeps the
  // pose it was detected with; the graph holds both edges.
  std::vector<GraphEdge> validation_edges;
};

// The edit's graph edges in the order they are stored and applied: odometry,
// validation edges, loop, additional loops (the new closures' edges last, as
// the correction's residuals read them).
std::vector<const GraphEdge*> EdgesOf(const KeyframeEdit& edit);
// Its new closure records: `closure`, then the additional loops'.
std::vector<const ClosureRecord*> ClosuresOf(const KeyframeEdit& edit);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_MAP_EDIT_H_
