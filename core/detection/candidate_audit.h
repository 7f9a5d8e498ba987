// The audit record every detector keeps for each candidate it considers, and
// the step every detector ends with: marking the chosen record accepted and
// carrying its numbers into the closure's evidence. Written once here so the
// image, camera, laser and proposal paths audit in exactly the same shape.
#ifndef LOOPMAP_CORE_DETECTION_CANDIDATE_AUDIT_H_
#define LOOPMAP_CORE_DETECTION_CANDIDATE_AUDIT_H_

#include <string>

#include "core/graph/pose_graph.h"
#include "core/map_edit.h"

namespace loopmap {

// A record for `candidate` as seen from a query node at `T_world_estimate`
// with positional `variance`; stage, outcome and reason are the caller's.
inline CandidateAudit StartAudit(NodeId query, const Pose2& T_world_estimate, double variance,
                                 const GraphNode& candidate, double score,
                                 const std::vector<AuditThreshold>& thresholds) {
  CandidateAudit audit;
  audit.query = query;
  audit.candidate = candidate.id;
  audit.appearance_score = score;
  audit.distance_m = Distance(candidate.T_world_node, T_world_estimate);
  audit.variance_m = variance;
  audit.thresholds = thresholds;
  return audit;
}

// Marks `chosen` accepted with `reason`; the evidence starts from its numbers
// (the caller adds the relative pose, covariance and method).
inline ClosureEvidence AcceptAudited(CandidateAudit& chosen, std::string reason) {
  chosen.outcome = AuditOutcome::kAccepted;
  chosen.reason = std::move(reason);
  ClosureEvidence evidence;
  evidence.appearance_score = chosen.appearance_score;
  evidence.distance_m = chosen.distance_m;
  evidence.matches = chosen.matches;
  evidence.inliers = chosen.inliers;
  return evidence;
}

}  // namespace loopmap

#endif  // LOOPMAP_CORE_DETECTION_CANDIDATE_AUDIT_H_
