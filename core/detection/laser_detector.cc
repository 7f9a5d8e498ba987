#include "core/detection/laser_detector.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "absl/strings/str_format.h"
#include "base/status_macros.h"
#include "core/detection/candidate_audit.h"
#include "core/detection/pose_consistency.h"

namespace loopmap {

absl::Status LaserDetectorOptions::Validate() const {
  LM_RETURN_IF_ERROR(descriptor.Validate());
  LM_RETURN_IF_ERROR(icp.Validate());
  if (top_k < 1 || verify_candidates < 0 || !(max_descriptor_distance > 0) ||
      !(gate_variance_scale > 0) || !(gate_min_radius_m >= 0)) {
    return absl::InvalidArgumentError("laser detector options out of range");
  }
  return absl::OkStatus();
}

std::string LaserDetectorOptions::ThresholdsJson() const {
  return absl::StrFormat(R"({"top_k":%d,"verify_candidates":%d,"max_descriptor_distance":%g,)"
                         R"("gate_min_radius_m":%g,"min_overlap":%g,"max_mean_residual_m":%g})",
                         top_k, verify_candidates, max_descriptor_distance, gate_min_radius_m,
                         icp.min_overlap, icp.max_mean_residual_m);
}

Detection DetectLaser(const LaserQuery& query, const LaserMapView& map,
                      const LaserDetectorOptions& options) {
  Detection detection;
  if (query.descriptor == nullptr || query.points == nullptr || map.index.size() == 0) {
    return detection;
  }
  const std::string thresholds = options.ThresholdsJson();
  const std::vector<ScanContextIndex::Match> matches =
      map.index.Query(*query.descriptor, static_cast<size_t>(options.top_k), map.eligible);
  const double gate_radius =
      std::max(options.gate_min_radius_m, options.gate_variance_scale * query.variance);
  int verified = 0;
  std::optional<size_t> best;
  double best_overlap = 0.0;
  Icp2dResult best_result;
  for (const ScanContextIndex::Match& match : matches) {
    const GraphNode& node = map.graph.nodes[static_cast<size_t>(match.id.value())];
    CandidateAudit audit = StartAudit(query.id, query.T_world_estimate, query.variance, node,
                                      match.distance, thresholds);
    audit.outcome = "rejected";
    if (match.distance > options.max_descriptor_distance) {
      audit.stage = "retrieval";
      audit.reason = absl::StrFormat("scan context distance %.3f > %.3f", match.distance,
                                     options.max_descriptor_distance);
    } else if (audit.distance_m > gate_radius) {
      audit.stage = "gate";
      audit.reason =
          absl::StrFormat("distance %.2f m > variance gate %.2f m", audit.distance_m, gate_radius);
    } else if (verified >= options.verify_candidates) {
      audit.stage = "verification";
      audit.reason = "not registered: verification budget spent on better candidates";
    } else {
      ++verified;
      audit.stage = "verification";
      const LaserPoints* reference = map.points(match.id);
      if (reference == nullptr) {
        audit.reason = "no stored scan to register against";
      } else {
        Icp2dResult result = RegisterScans(*reference, *query.points,
                                           {0.0, 0.0, match.yaw_candidate_query_rad}, options.icp);
        audit.matches = result.correspondences;
        audit.inliers = static_cast<int>(std::lround(result.overlap_ratio * result.sensor_points));
        audit.reason = result.reason;
        std::array<double, 9> covariance;
        for (int r = 0; r < 3; ++r) {
          for (int c = 0; c < 3; ++c) covariance[3 * r + c] = result.covariance(r, c);
        }
        const double sigma_p = std::max(options.min_position_sigma_m, query.variance);
        const PoseInnovation innovation = PoseInnovationOf(
            Between(node.T_world_node, query.T_world_estimate), result.T_reference_sensor,
            covariance, sigma_p,
            std::max(options.min_heading_sigma_rad, options.heading_sigma_per_metre * sigma_p));
        if (result.accepted && !(innovation.mahalanobis_sq <= options.max_mahalanobis_sq)) {
          result.accepted = false;
          audit.reason = absl::StrFormat(
              "registration contradicts the estimate: Mahalanobis^2 %.1f > %.2f (%.2f m, %.2f "
              "rad off)",
              innovation.mahalanobis_sq, options.max_mahalanobis_sq,
              std::hypot(innovation.error.x, innovation.error.y), innovation.error.theta);
        }
        if (result.accepted) {
          audit.stage = "selection";
          audit.outcome = "not_selected";
          if (result.overlap_ratio > best_overlap) {
            best_overlap = result.overlap_ratio;
            best = detection.audit.size();
            best_result = result;
          }
        }
      }
    }
    detection.audit.push_back(std::move(audit));
  }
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
  accepted.evidence.method = "scan_context+plicp";
  accepted.heading_sigma_rad = std::sqrt(std::max(best_result.covariance(2, 2), 1e-8));
  detection.accepted = accepted;
  return detection;
}

}  // namespace loopmap
