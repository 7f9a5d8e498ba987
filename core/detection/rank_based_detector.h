// The rank-based loop-closure framework of Lui & Jarvis §5.1, as a pure
// function from (query, map view) to a decision with a full audit trail.
//
//   retrieval  top S nodes by Haar score, among nodes not excluded as recent;
//              a score must be below T_S
//   gate       distance to the robot's estimate within its variance
//   verify     feature correspondences with RANSAC; fewer than the
//              correspondence threshold rejects
//   select     the surviving candidate closest to the robot's estimate,
//              accepted only within T_D
//   register   with depth on both panoramas, the metric relative pose of the
//              selected pair (panorama_registration.h); else position-only
//
// Every candidate considered ends up in the audit with the stage it reached,
// its numbers, and the thresholds in force. Thread-safe: no state.
#ifndef LOOPMAP_CORE_DETECTION_RANK_BASED_DETECTOR_H_
#define LOOPMAP_CORE_DETECTION_RANK_BASED_DETECTOR_H_

#include <optional>
#include <vector>

#include "absl/functional/function_ref.h"
#include "core/appearance/haar_index.h"
#include "core/detection/rank_based_options.h"
#include "core/graph/pose_graph.h"
#include "core/map_edit.h"
#include "core/verification/image_features.h"
#include "core/verification/panorama_verifier.h"

namespace loopmap {

struct DetectionQuery {
  NodeId id;                                 // The node the keyframe will become.
  Pose2 T_world_estimate;                    // The robot's estimate from odometry.
  double variance = 0.0;                     // Its positional variance, metres.
  const HaarSignature* signature = nullptr;  // Required.
  const ImageFeatures* features = nullptr;   // Null: nothing can be verified.
  bool panoramic = false;
  // Per-column depth of the panorama, or null / empty: no metric pose.
  const std::vector<float>* depth = nullptr;
};

// A map without per-node depth.
inline const std::vector<float>* NoDepth(NodeId) { return nullptr; }

// What the detector may read of the map. Borrowed for the call.
struct DetectionMapView {
  const HaarIndex& haar;
  const PoseGraph& graph;
  // Features stored for a node, or null.
  absl::FunctionRef<const ImageFeatures*(NodeId)> features;
  // False for nodes that must not be candidates (recent, same odometry chain).
  absl::FunctionRef<bool(NodeId)> eligible;
  // A node's panorama depth, or null.
  absl::FunctionRef<const std::vector<float>*(NodeId)> depth = NoDepth;
};

struct AcceptedCandidate {
  NodeId matched;
  ClosureEvidence evidence;
  double heading_sigma_rad = 0.0;
};

struct Detection {
  std::vector<CandidateAudit> audit;
  std::optional<AcceptedCandidate> accepted;
  int retrieved = 0;  // Candidates below T_S.
};

Detection DetectRankBased(const DetectionQuery& query, const DetectionMapView& map,
                          const RankBasedOptions& options,
                          const PanoramaVerifierOptions& verifier_options);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_DETECTION_RANK_BASED_DETECTOR_H_
