#include "core/detection/laser_detector.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <optional>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "base/status_macros.h"
#include "core/detection/candidate_audit.h"
#include "core/detection/pose_consistency.h"

namespace loopmap {

absl::Status LaserDetectorOptions::Validate() const {
  LM_RETURN_IF_ERROR(descriptor.Validate());
  LM_RETURN_IF_ERROR(icp.Validate());
  if (top_k < 1 || verify_candidates < 0 || !(max_descriptor_distance > 0) ||
      !(gate_variance_scale > 0) || !(gate_min_radius_m >= 0) || spatial_candidates < 0 ||
      spatial_min_spacing < 0 || max_registrations < 0 || max_query_points < 0 ||
      !(spatial_max_distance_m >= 0) || !(max_registered_distance_m > 0) ||
      !(max_free_space_violation >= 0) || !(free_space_tolerance_m > 0)) {
    return absl::InvalidArgumentError("laser detector options out of range");
  }
  return absl::OkStatus();
}

std::vector<AuditThreshold> LaserDetectorOptions::Thresholds() const {
  return {{"top_k", int64_t{top_k}},
          {"verify_candidates", int64_t{verify_candidates}},
          {"max_descriptor_distance", max_descriptor_distance},
          {"gate_variance_scale", gate_variance_scale},
          {"gate_on_both_variances", gate_on_both_variances},
          {"gate_min_radius_m", gate_min_radius_m},
          {"min_overlap", icp.min_overlap},
          {"max_mean_residual_m", icp.max_mean_residual_m},
          {"min_information_condition", icp.min_information_condition},
          {"spatial_candidates", int64_t{spatial_candidates}},
          {"max_registrations", int64_t{max_registrations}},
          {"max_free_space_violation", max_free_space_violation}};
}

namespace {

struct Seeded {
  Icp2dResult result;
  std::string seed;
};

// Both estimates are uncertain: each node's variance is its radius from the
// map's anchor, so the two can be off from each other by their sum.
double PairGateRadius(double query_variance, double node_variance,
                      const LaserDetectorOptions& options) {
  const double variance =
      options.gate_on_both_variances ? query_variance + node_variance : query_variance;
  return std::max(options.gate_min_radius_m, options.gate_variance_scale * variance);
}

}  // namespace

Detection DetectLaser(const LaserQuery& query, const LaserMapView& map,
                      const LaserDetectorOptions& options) {
  Detection detection;
  if (query.descriptor == nullptr || query.points == nullptr || map.index.size() == 0) {
    return detection;
  }
  const std::vector<AuditThreshold> thresholds = options.Thresholds();
  const std::vector<ScanContextIndex::Match> matches =
      map.index.Query(*query.descriptor, static_cast<size_t>(options.top_k), map.eligible);
  const double gate_radius =
      std::max(options.gate_min_radius_m, options.gate_variance_scale * query.variance);

  // Candidates to register: retrieved ones that pass the distance and the
  // gate (in retrieval order), then the nodes nearest the estimate.
  struct Candidate {
    NodeId id;
    double score = 0.0;
    std::optional<double> yaw;  // Scan Context yaw, retrieved candidates only.
  };
  std::vector<Candidate> candidates;
  std::vector<CandidateAudit> audits;
  std::vector<bool> awaiting;  // Per audit record: its candidate is still to be registered.
  for (const ScanContextIndex::Match& match : matches) {
    const GraphNode& node = map.graph.nodes[static_cast<size_t>(match.id.value())];
    CandidateAudit audit = StartAudit(query.id, query.T_world_estimate, query.variance, node,
                                      match.distance, thresholds);
    audit.outcome = AuditOutcome::kRejected;
    if (match.distance > options.max_descriptor_distance) {
      audit.stage = AuditStage::kRetrieval;
      audit.reason = absl::StrFormat("scan context distance %.3f > %.3f", match.distance,
                                     options.max_descriptor_distance);
    } else if (const double gate = PairGateRadius(query.variance, node.variance, options);
               audit.distance_m > gate) {
      audit.stage = AuditStage::kGate;
      audit.reason = absl::StrFormat(
          "distance %.2f m > variance gate %.2f m (%.1f x (%.2f m + %.2f m))", audit.distance_m,
          gate, options.gate_variance_scale, query.variance, node.variance);
    } else if (static_cast<int>(candidates.size()) >= options.verify_candidates) {
      audit.stage = AuditStage::kVerification;
      audit.reason = "not registered: verification budget spent on better candidates";
    } else {
      candidates.push_back({match.id, match.distance, match.yaw_candidate_query_rad});
    }
    awaiting.push_back(audit.reason.empty());
    audits.push_back(std::move(audit));
  }
  if (options.spatial_candidates > 0) {
    std::vector<std::pair<double, NodeId>> near;
    for (const GraphNode& node : map.graph.nodes) {
      const double d = Distance(node.T_world_node, query.T_world_estimate);
      if (d <= std::min(gate_radius, options.spatial_max_distance_m) && node.id != query.id) {
        near.push_back({d, node.id});
      }
    }
    std::sort(near.begin(), near.end());
    std::vector<NodeId> taken;
    for (const Candidate& c : candidates) taken.push_back(c.id);
    int added = 0;
    for (const auto& [d, id] : near) {
      if (added >= options.spatial_candidates) break;
      bool close = false;
      for (NodeId t : taken) {
        close = close || std::abs(t.value() - id.value()) < options.spatial_min_spacing;
      }
      if (close || !map.eligible(id)) continue;
      taken.push_back(id);
      ++added;
      candidates.push_back({id, 1.0, std::nullopt});
      const GraphNode& node = map.graph.nodes[static_cast<size_t>(id.value())];
      CandidateAudit audit =
          StartAudit(query.id, query.T_world_estimate, query.variance, node, 1.0, thresholds);
      audit.outcome = AuditOutcome::kRejected;
      awaiting.push_back(true);
      audits.push_back(std::move(audit));
    }
  }

  const LaserPoints sensor = DecimatePoints(*query.points, options.max_query_points);
  const double sector = 2.0 * std::numbers::pi / options.descriptor.num_sectors;
  int registrations = 0;
  std::optional<size_t> best;
  double best_overlap = 0.0;
  Icp2dResult best_result;
  // Audit records of retrieved candidates come first, in candidate order for
  // the registered ones; spatial ones follow.
  size_t audit_at = 0;
  for (const Candidate& candidate : candidates) {
    while (audits[audit_at].candidate != candidate.id || !awaiting[audit_at]) ++audit_at;
    awaiting[audit_at] = false;
    CandidateAudit& audit = audits[audit_at];
    audit.stage = AuditStage::kVerification;
    const GraphNode& node = map.graph.nodes[static_cast<size_t>(candidate.id.value())];
    const LaserPoints* reference = map.points(candidate.id);
    if (reference == nullptr) {
      audit.reason = "no stored scan to register against";
      continue;
    }
    const Pose2 predicted = Between(node.T_world_node, query.T_world_estimate);
    std::vector<std::pair<Pose2, std::string>> seeds;
    if (candidate.yaw) seeds.push_back({{0.0, 0.0, *candidate.yaw}, "scan context yaw"});
    if (options.seed_from_prediction || !candidate.yaw) seeds.push_back({predicted, "prediction"});
    if (candidate.yaw && options.seed_neighbour_sectors) {
      seeds.push_back({{0.0, 0.0, WrapAngle(*candidate.yaw + sector)}, "yaw + 1 sector"});
      seeds.push_back({{0.0, 0.0, WrapAngle(*candidate.yaw - sector)}, "yaw - 1 sector"});
    }
    const double sigma_p = std::max(options.min_position_sigma_m, query.variance);
    const double sigma_theta =
        std::max(options.min_heading_sigma_rad, options.heading_sigma_per_metre * sigma_p);
    bool tried = false;
    for (const auto& [seed, seed_name] : seeds) {
      if (registrations >= options.max_registrations) break;
      ++registrations;
      tried = true;
      Icp2dResult result = RegisterScans(*reference, sensor, seed, options.icp);
      audit.matches = result.correspondences;
      audit.inliers = static_cast<int>(std::lround(result.overlap_ratio * result.sensor_points));
      audit.reason = absl::StrCat(result.reason, " [seed: ", seed_name, "]");
      std::array<double, 9> covariance;
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) covariance[3 * r + c] = result.covariance(r, c);
      }
      const PoseInnovation innovation =
          PoseInnovationOf(predicted, result.T_reference_sensor, covariance, sigma_p, sigma_theta);
      const double registered_m =
          std::hypot(result.T_reference_sensor.x, result.T_reference_sensor.y);
      if (result.accepted && registered_m > options.max_registered_distance_m) {
        result.accepted = false;
        audit.reason = absl::StrFormat("registered %.2f m apart > %.2f m [seed: %s]", registered_m,
                                       options.max_registered_distance_m, seed_name);
      }
      if (result.accepted && !(innovation.mahalanobis_sq <= options.max_mahalanobis_sq)) {
        result.accepted = false;
        audit.reason = absl::StrFormat(
            "registration contradicts the estimate: Mahalanobis^2 %.1f > %.2f (%.2f m, %.2f "
            "rad off) [seed: %s]",
            innovation.mahalanobis_sq, options.max_mahalanobis_sq,
            std::hypot(innovation.error.x, innovation.error.y), innovation.error.theta, seed_name);
      }
      if (result.accepted) {
        // Both ways: a wrong fit may hide the contradiction on one side.
        const ScanAgreement seen_by_query = AgreementAlongBeams(
            sensor, *reference, Inverse(result.T_reference_sensor), options.free_space_tolerance_m);
        const ScanAgreement seen_by_candidate = AgreementAlongBeams(
            *reference, sensor, result.T_reference_sensor, options.free_space_tolerance_m);
        const double violation =
            std::max(seen_by_query.violation_ratio(), seen_by_candidate.violation_ratio());
        if (violation > options.max_free_space_violation) {
          result.accepted = false;
          audit.reason = absl::StrFormat(
              "free-space violation %.2f > %.2f: one scan sees through the other's surfaces "
              "[seed: %s]",
              violation, options.max_free_space_violation, seed_name);
        }
      }
      if (result.accepted) {
        audit.stage = AuditStage::kSelection;
        audit.outcome = AuditOutcome::kNotSelected;
        if (result.overlap_ratio > best_overlap) {
          best_overlap = result.overlap_ratio;
          best = audit_at;
          best_result = result;
        }
        break;
      }
    }
    if (!tried) audit.reason = "not registered: registration budget spent on better candidates";
  }
  detection.audit = std::move(audits);
  detection.retrieved = static_cast<int>(matches.size());
  if (!best) return detection;
  CandidateAudit& chosen = detection.audit[*best];
  AcceptedCandidate accepted;
  accepted.matched = chosen.candidate;
  accepted.evidence = AcceptAudited(
      chosen, absl::StrFormat("ICP overlap %.2f, residual %.3f m", best_result.overlap_ratio,
                              best_result.mean_residual_m));
  accepted.evidence.T_matched_query = best_result.T_reference_sensor;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c)
      accepted.evidence.covariance[3 * r + c] = best_result.covariance(r, c);
  }
  accepted.evidence.method = PoseMethod::kScanIcp;
  accepted.heading_sigma_rad = std::sqrt(std::max(best_result.covariance(2, 2), 1e-8));
  detection.accepted = accepted;
  return detection;
}

}  // namespace loopmap
