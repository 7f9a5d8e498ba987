#include "core/detection/rank_based_detector.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <string>

#include "absl/strings/str_format.h"
#include "core/detection/candidate_audit.h"

namespace loopmap {
namespace {

void Reject(CandidateAudit& audit, AuditStage stage, std::string reason) {
  audit.stage = stage;
  audit.outcome = AuditOutcome::kRejected;
  audit.reason = std::move(reason);
}

// Position-only constraint: the robot is near the matched node, at the heading
// the column shift says; the covariance states how little is known about x, y.
ClosureEvidence PositionOnlyEvidence(const DetectionQuery& query, ClosureEvidence evidence,
                                     double heading_change, double heading_sigma,
                                     const RankBasedOptions& options) {
  evidence.T_matched_query = {0.0, 0.0, WrapAngle(heading_change)};
  const double s2 = options.closure_position_sigma_m * options.closure_position_sigma_m;
  evidence.covariance = {s2, 0, 0, 0, s2, 0, 0, 0, heading_sigma * heading_sigma};
  evidence.method = query.panoramic ? PoseMethod::kPanoramaColumnShift : PoseMethod::kPositionOnly;
  return evidence;
}

// The metric constraint from both panoramas' depth, or nullopt with why in
// `why_not` (the caller falls back to position-only).
std::optional<ClosureEvidence> MetricEvidence(const DetectionQuery& query,
                                              const ImageFeatures& candidate_features,
                                              const std::vector<float>* candidate_depth,
                                              const std::vector<FeatureMatch>& inliers,
                                              double heading_change, ClosureEvidence evidence,
                                              const RankBasedOptions& options,
                                              double heading_tolerance, std::string& why_not) {
  if (!options.metric_from_depth || evidence.inliers < options.metric_min_inliers ||
      !query.panoramic || query.depth == nullptr || query.depth->empty() ||
      candidate_depth == nullptr || candidate_depth->empty()) {
    return std::nullopt;
  }
  absl::StatusOr<RigidRegistration> registration =
      RegisterPanoramaPair(*query.features, *query.depth, candidate_features, *candidate_depth,
                           inliers, options.registration);
  if (!registration.ok()) {
    why_not = std::string(registration.status().message());
    return std::nullopt;
  }
  why_not = MetricPoseProblem(*registration, heading_change, heading_tolerance);
  if (!why_not.empty()) return std::nullopt;
  evidence.T_matched_query = registration->planar;
  evidence.T_matched_query.theta = WrapAngle(evidence.T_matched_query.theta);
  evidence.covariance = registration->covariance;
  evidence.method = PoseMethod::kPanoramaDepth;
  evidence.method_detail = registration->reason;
  return evidence;
}

}  // namespace

Detection DetectRankBased(const DetectionQuery& query, const DetectionMapView& map,
                          const RankBasedOptions& options,
                          const PanoramaVerifierOptions& verifier_options) {
  Detection detection;
  if (query.signature == nullptr || map.haar.size() == 0) return detection;
  const std::vector<AuditThreshold> thresholds = options.Thresholds();

  const std::vector<HaarIndex::ScoredNode> ranked =
      map.haar.Query(*query.signature, static_cast<size_t>(options.top_s), map.eligible);

  struct Survivor {
    size_t audit_index;
    double heading_change;
    double heading_sigma;
    std::vector<FeatureMatch> inlier_matches;  // For the metric step.
  };
  std::vector<Survivor> survivors;
  const double gate_radius =
      std::max(options.gate_min_radius_m, options.gate_variance_scale * query.variance);

  for (const HaarIndex::ScoredNode& scored : ranked) {
    CandidateAudit audit = StartAudit(query.id, query.T_world_estimate, query.variance,
                                      map.graph.nodes[static_cast<size_t>(scored.id.value())],
                                      scored.score, thresholds);
    if (!(scored.score < options.max_appearance_score)) {
      Reject(audit, AuditStage::kRetrieval,
             absl::StrFormat("appearance score %.2f >= T_S %.2f", scored.score,
                             options.max_appearance_score));
      detection.audit.push_back(std::move(audit));
      continue;
    }
    ++detection.retrieved;
    if (audit.distance_m > gate_radius) {
      Reject(
          audit, AuditStage::kGate,
          absl::StrFormat("distance %.2f m > variance gate %.2f m", audit.distance_m, gate_radius));
      detection.audit.push_back(std::move(audit));
      continue;
    }
    const ImageFeatures* candidate_features = map.features(scored.id);
    if (query.features == nullptr || candidate_features == nullptr) {
      Reject(audit, AuditStage::kVerification, "no image features to verify with");
      detection.audit.push_back(std::move(audit));
      continue;
    }
    PanoramaVerification verification =
        VerifyPanoramaPair(*query.features, *candidate_features, verifier_options);
    audit.matches = verification.matches;
    audit.inliers = verification.inliers;
    if (verification.inliers < options.min_inliers) {
      Reject(audit, AuditStage::kVerification,
             absl::StrFormat("%d inliers < %d", verification.inliers, options.min_inliers));
      detection.audit.push_back(std::move(audit));
      continue;
    }
    audit.stage = AuditStage::kSelection;
    audit.outcome = AuditOutcome::kNotSelected;
    survivors.push_back({detection.audit.size(),
                         query.panoramic ? verification.heading_change_rad : 0.0,
                         query.panoramic ? std::max(verification.heading_sigma_rad, 1e-3)
                                         : options.non_panoramic_heading_sigma_rad,
                         std::move(verification.inlier_matches)});
    detection.audit.push_back(std::move(audit));
  }
  if (survivors.empty()) return detection;

  const Survivor& best = *std::min_element(survivors.begin(), survivors.end(),
                                           [&](const Survivor& a, const Survivor& b) {
                                             return detection.audit[a.audit_index].distance_m <
                                                    detection.audit[b.audit_index].distance_m;
                                           });
  CandidateAudit& chosen = detection.audit[best.audit_index];
  for (const Survivor& s : survivors) {
    if (&s != &best) {
      detection.audit[s.audit_index].reason =
          absl::StrFormat("a closer candidate was selected (node %d)", chosen.candidate.value());
    }
  }
  if (!(chosen.distance_m < options.max_selection_distance_m)) {
    Reject(chosen, AuditStage::kSelection,
           absl::StrFormat("closest candidate at %.2f m >= T_D %.2f m", chosen.distance_m,
                           options.max_selection_distance_m));
    return detection;
  }
  ClosureEvidence evidence = AcceptAudited(
      chosen,
      absl::StrFormat("%d inliers, %.2f m from the estimate", chosen.inliers, chosen.distance_m));
  std::string why_not;
  std::optional<ClosureEvidence> metric = MetricEvidence(
      query, *map.features(chosen.candidate), map.depth(chosen.candidate), best.inlier_matches,
      best.heading_change, evidence, options, verifier_options.heading_tolerance_rad, why_not);
  if (metric) {
    const double yaw_sigma = std::sqrt(metric->covariance[8]);
    detection.accepted = AcceptedCandidate{chosen.candidate, *std::move(metric), yaw_sigma};
    return detection;
  }
  if (!why_not.empty()) chosen.reason += "; position-only: " + why_not;
  detection.accepted =
      AcceptedCandidate{chosen.candidate,
                        PositionOnlyEvidence(query, std::move(evidence), best.heading_change,
                                             best.heading_sigma, options),
                        best.heading_sigma};
  return detection;
}

}  // namespace loopmap
