#include "core/detection/proposed_loop_gate.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/strings/str_format.h"
#include "core/detection/candidate_audit.h"
#include "core/detection/pose_consistency.h"

namespace loopmap {

absl::Status ProposedLoopOptions::Validate() const {
  if (!(max_mahalanobis_sq > 0) || !(min_position_sigma_m > 0) || !(heading_sigma_per_metre >= 0) ||
      !(min_heading_sigma_rad > 0) || !(stamp_tolerance_s >= 0)) {
    return absl::InvalidArgumentError(
        "proposed_loops options: thresholds and sigmas must be positive");
  }
  if (max_accepted_per_keyframe < 1) {
    return absl::InvalidArgumentError(
        absl::StrFormat("proposed_loops.max_accepted_per_keyframe must be >= 1, got %d",
                        max_accepted_per_keyframe));
  }
  return absl::OkStatus();
}

std::vector<AuditThreshold> ProposedLoopOptions::Thresholds() const {
  return {{"max_mahalanobis_sq", max_mahalanobis_sq},
          {"min_position_sigma_m", min_position_sigma_m},
          {"heading_sigma_per_metre", heading_sigma_per_metre},
          {"min_heading_sigma_rad", min_heading_sigma_rad}};
}

absl::StatusOr<ProposedLoopDecision> GateProposedLoops(
    const DetectionQuery& query, const std::vector<ProposedLoop>& proposals, const PoseGraph& graph,
    absl::FunctionRef<std::optional<NodeId>(double)> node_at_stamp,
    const ProposedLoopOptions& options) {
  ProposedLoopDecision decision;
  const std::vector<AuditThreshold> thresholds = options.Thresholds();
  struct Passing {
    double mahalanobis_sq;
    size_t audit;
    ProposedLoopDecision::Accepted accepted;
  };
  std::vector<Passing> passing;
  for (size_t i = 0; i < proposals.size(); ++i) {
    const ProposedLoop& proposal = proposals[i];
    std::optional<NodeId> matched;
    if (proposal.matched_node) {
      if (*proposal.matched_node < static_cast<int64_t>(graph.nodes.size()) &&
          *proposal.matched_node != query.id.value()) {
        matched = NodeId(*proposal.matched_node);
      }
    } else {
      matched = node_at_stamp(*proposal.matched_stamp);
    }
    if (!matched) {
      return absl::NotFoundError(absl::StrFormat(
          "proposed_loops[%d]: %s is not an earlier node of this map", i,
          proposal.matched_node ? absl::StrFormat("matched_node %d", *proposal.matched_node)
                                : absl::StrFormat("matched_stamp %.6f", *proposal.matched_stamp)));
    }
    const GraphNode& node = graph.nodes[static_cast<size_t>(matched->value())];
    // Innovation: where the proposal puts the robot, seen from where the map
    // predicts it (both in the matched node's frame).
    const double sigma_p = std::max(options.min_position_sigma_m, query.variance);
    const double sigma_theta =
        std::max(options.min_heading_sigma_rad, options.heading_sigma_per_metre * sigma_p);
    const PoseInnovation innovation =
        PoseInnovationOf(Between(node.T_world_node, query.T_world_estimate),
                         proposal.T_matched_query, proposal.covariance, sigma_p, sigma_theta);
    const Pose2& e = innovation.error;
    const double mahalanobis_sq = innovation.mahalanobis_sq;

    CandidateAudit audit = StartAudit(query.id, query.T_world_estimate, query.variance, node,
                                      proposal.score, thresholds);
    audit.stage = AuditStage::kProposedGate;
    if (!(mahalanobis_sq <= options.max_mahalanobis_sq)) {
      audit.outcome = AuditOutcome::kRejected;
      audit.reason =
          absl::StrFormat("proposed by %s: Mahalanobis^2 %.2f > %.2f (innovation %.2f m, %.2f rad)",
                          proposal.source.empty() ? "the robot" : proposal.source, mahalanobis_sq,
                          options.max_mahalanobis_sq, std::hypot(e.x, e.y), WrapAngle(e.theta));
      decision.audit.push_back(std::move(audit));
      continue;
    }
    audit.outcome = AuditOutcome::kNotSelected;
    audit.reason = absl::StrFormat("proposed by %s: Mahalanobis^2 %.2f <= %.2f",
                                   proposal.source.empty() ? "the robot" : proposal.source,
                                   mahalanobis_sq, options.max_mahalanobis_sq);
    AcceptedCandidate accepted;
    accepted.matched = *matched;
    accepted.evidence.appearance_score = proposal.score;
    accepted.evidence.distance_m = audit.distance_m;
    accepted.evidence.T_matched_query = proposal.T_matched_query;
    accepted.evidence.covariance = proposal.covariance;
    accepted.evidence.method = PoseMethod::kProposed;
    accepted.evidence.method_detail = proposal.source.empty() ? "robot" : proposal.source;
    accepted.heading_sigma_rad = std::sqrt(proposal.covariance[8]);
    passing.push_back({mahalanobis_sq, decision.audit.size(), {accepted, proposal.source}});
    decision.audit.push_back(std::move(audit));
  }
  // Most consistent first; the first proposal wins a tie, as before.
  std::stable_sort(passing.begin(), passing.end(), [](const Passing& a, const Passing& b) {
    return a.mahalanobis_sq < b.mahalanobis_sq;
  });
  for (Passing& p : passing) {
    if (static_cast<int>(decision.accepted.size()) >= options.max_accepted_per_keyframe) break;
    const bool node_taken =
        std::any_of(decision.accepted.begin(), decision.accepted.end(),
                    [&](const ProposedLoopDecision::Accepted& a) {
                      return a.candidate.matched == p.accepted.candidate.matched;
                    });
    if (node_taken) continue;
    decision.audit[p.audit].outcome = AuditOutcome::kAccepted;
    decision.accepted.push_back(std::move(p.accepted));
  }
  return decision;
}

}  // namespace loopmap
