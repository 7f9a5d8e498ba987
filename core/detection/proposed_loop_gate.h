// ProposedLoopGate: decides on loop candidates a robot proposes itself (e.g.
// from its own scan matcher), the same way for every robot: a proposal is
// accepted only if its relative pose agrees with the map's current estimate
// within the combined uncertainty (a chi-square test on the SE(2) innovation),
// and every proposal, accepted or not, is audited with its numbers.
//
// A proposal naming a node (or stamp) the map does not have is bad input: the
// whole keyframe is refused with NOT_FOUND, so nothing is stored.
// Thread-safety: a pure function.
#ifndef LOOPMAP_CORE_DETECTION_PROPOSED_LOOP_GATE_H_
#define LOOPMAP_CORE_DETECTION_PROPOSED_LOOP_GATE_H_

#include <optional>
#include <string>
#include <vector>

#include "absl/functional/function_ref.h"
#include "absl/status/statusor.h"
#include "core/detection/proposed_loop.h"
#include "core/detection/rank_based_detector.h"

namespace loopmap {

struct ProposedLoopOptions {
  // Squared Mahalanobis distance of the innovation above which a proposal is
  // rejected. Default chi2(3 dof) at 0.99 = 11.34: a true loop fails 1 % of
  // the time; a loop several sigmas off never passes.
  double max_mahalanobis_sq = 11.34;
  // Position uncertainty of the prediction: the robot's positional variance
  // (metres), floored here so a robot that has barely moved is not judged
  // with zero uncertainty.
  double min_position_sigma_m = 0.2;
  // Heading uncertainty of the prediction per metre of positional variance,
  // floored at min_heading_sigma_rad.
  double heading_sigma_per_metre = 0.1;
  double min_heading_sigma_rad = 0.05;
  // A matched_stamp names the node whose stamp is nearest, within this.
  double stamp_tolerance_s = 0.05;
  // Default 1. How many passing proposals one keyframe may close, most
  // consistent first, one per matched node. A pose-graph file has up to 5
  // loops on one node (M3500: 1954 loops on 1374 nodes), so `loopmap import`
  // raises it for its map (MapOptions.proposed_loops_per_keyframe); a live
  // robot's proposals keep 1, the setting the TUC corridor numbers are for.
  int max_accepted_per_keyframe = 1;

  absl::Status Validate() const;
  // Recorded with every audited candidate.
  std::vector<AuditThreshold> Thresholds() const;
};

struct ProposedLoopDecision {
  struct Accepted {
    AcceptedCandidate candidate;
    std::string source;
  };
  std::vector<CandidateAudit> audit;  // One record per proposal.
  // The passing proposals, most consistent first, at most
  // max_accepted_per_keyframe and one per matched node; their audits say
  // "accepted", other passing ones "not_selected".
  std::vector<Accepted> accepted;
};

// `node_at_stamp` returns the node created from the keyframe with that stamp
// (nearest within the tolerance), or nullopt.
//
// Proposals to recent nodes are NOT excluded, unlike the map's own
// retrieval: on the TUC corridor run, rejecting those within 8 m of travel
// let 277 false closures through (map RMSE 65.9 m) where keeping them gave
// 12 (3.6 m): short-range proposals hold the estimate where odometry alone
// drifts, which keeps the chi-square gate sharp for the long-range ones.
absl::StatusOr<ProposedLoopDecision> GateProposedLoops(
    const DetectionQuery& query, const std::vector<ProposedLoop>& proposals, const PoseGraph& graph,
    absl::FunctionRef<std::optional<NodeId>(double)> node_at_stamp,
    const ProposedLoopOptions& options);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_DETECTION_PROPOSED_LOOP_GATE_H_
