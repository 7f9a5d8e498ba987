#include "core/detection/bow_detector.h"

#include <algorithm>

#include "absl/strings/str_format.h"
#include "base/status_macros.h"
#include "core/detection/candidate_audit.h"

namespace loopmap {

absl::Status BowDetectorOptions::Validate() const {
  LM_RETURN_IF_ERROR(vocabulary.Validate());
  LM_RETURN_IF_ERROR(verifier.Validate());
  if (top_k < 1 || !(gate_variance_scale > 0) || !(gate_min_radius_m >= 0) ||
      !(closure_position_sigma_m > 0) || !(heading_sigma_rad > 0)) {
    return absl::InvalidArgumentError("bow detector options out of range");
  }
  return absl::OkStatus();
}

std::vector<AuditThreshold> BowDetectorOptions::Thresholds() const {
  return {{"top_k", int64_t{top_k}},
          {"min_score", min_score},
          {"min_inliers", int64_t{verifier.min_inliers}},
          {"ransac_threshold_px", verifier.ransac_threshold_px},
          {"gate_min_radius_m", gate_min_radius_m}};
}

Detection DetectBow(const BowQuery& query, const BowMapView& map,
                    const BowDetectorOptions& options) {
  Detection detection;
  if (query.bag == nullptr || query.features == nullptr || map.index.size() == 0) {
    return detection;
  }
  const std::vector<AuditThreshold> thresholds = options.Thresholds();
  const auto ranked = map.index.Query(*query.bag, static_cast<size_t>(options.top_k), map.eligible);
  const double gate_radius =
      std::max(options.gate_min_radius_m, options.gate_variance_scale * query.variance);
  std::optional<size_t> best;
  double best_rank = 0.0;
  for (const auto& scored : ranked) {
    CandidateAudit audit = StartAudit(query.id, query.T_world_estimate, query.variance,
                                      map.graph.nodes[static_cast<size_t>(scored.id.value())],
                                      scored.score, thresholds);
    audit.outcome = AuditOutcome::kRejected;
    const ImageFeatures* candidate = map.features(scored.id);
    if (scored.score < options.min_score) {
      audit.stage = AuditStage::kRetrieval;
      audit.reason = absl::StrFormat("BoW score %.3f < %.3f", scored.score, options.min_score);
    } else if (audit.distance_m > gate_radius) {
      audit.stage = AuditStage::kGate;
      audit.reason =
          absl::StrFormat("distance %.2f m > variance gate %.2f m", audit.distance_m, gate_radius);
    } else if (candidate == nullptr) {
      audit.stage = AuditStage::kVerification;
      audit.reason = "no stored features to verify with";
    } else {
      audit.stage = AuditStage::kVerification;
      absl::StatusOr<PerspectiveVerification> verification =
          VerifyPerspective(*query.features, *candidate, options.verifier);
      if (!verification.ok()) {
        audit.reason = std::string(verification.status().message());
      } else {
        audit.matches = verification->matches;
        audit.inliers = verification->inliers;
        audit.reason = verification->reason;
        if (verification->accepted) {
          audit.stage = AuditStage::kSelection;
          audit.outcome = AuditOutcome::kNotSelected;
          const double rank = scored.score * verification->inliers;
          if (!best || rank > best_rank) {
            best = detection.audit.size();
            best_rank = rank;
          }
        }
      }
    }
    detection.audit.push_back(std::move(audit));
  }
  detection.retrieved = static_cast<int>(ranked.size());
  if (!best) return detection;
  CandidateAudit& chosen = detection.audit[*best];
  AcceptedCandidate accepted;
  accepted.matched = chosen.candidate;
  accepted.evidence = AcceptAudited(
      chosen, absl::StrFormat("BoW %.3f x %d inliers, %.2f m from the estimate",
                              chosen.appearance_score, chosen.inliers, chosen.distance_m));
  const double s2 = options.closure_position_sigma_m * options.closure_position_sigma_m;
  accepted.evidence.covariance = {
      s2, 0, 0, 0, s2, 0, 0, 0, options.heading_sigma_rad * options.heading_sigma_rad};
  accepted.evidence.method = PoseMethod::kBowPerspective;
  accepted.heading_sigma_rad = options.heading_sigma_rad;
  detection.accepted = accepted;
  return detection;
}

}  // namespace loopmap
