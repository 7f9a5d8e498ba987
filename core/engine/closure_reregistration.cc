#include "core/engine/closure_reregistration.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_format.h"
#include "core/verification/panorama_registration.h"
#include "core/verification/panorama_verifier.h"

namespace loopmap::engine_internal {

std::optional<Reregistration> ReregisterValidatedClosure(const MapState& state,
                                                         const ClosureRecord& closure,
                                                         const EngineOptions& options,
                                                         std::string& why_not) {
  why_not.clear();
  const PoseMethod method = closure.evidence.method;
  if (!options.validation.reregister_validated || !options.detection.metric_from_depth ||
      closure.detector != ClosureDetector::kRankBased ||
      (method != PoseMethod::kPanoramaColumnShift && method != PoseMethod::kPositionOnly)) {
    return std::nullopt;
  }
  const ImageFeatures* query = state.features(closure.query);
  const ImageFeatures* matched = state.features(closure.matched);
  const std::vector<float>* query_depth = state.depth(closure.query);
  const std::vector<float>* matched_depth = state.depth(closure.matched);
  if (query == nullptr || matched == nullptr) {
    why_not = "a keyframe has no image features";
    return std::nullopt;
  }
  if (query_depth == nullptr || query_depth->empty() || matched_depth == nullptr ||
      matched_depth->empty()) {
    why_not = "a keyframe has no panorama depth";
    return std::nullopt;
  }
  // The same verification and registration the detector ran, without its
  // metric_min_inliers: validation has settled what that bound guards.
  const PanoramaVerification verification = VerifyPanoramaPair(*query, *matched, options.verifier);
  if (!verification.accepted) {
    why_not = "verification: " + verification.reason;
    return std::nullopt;
  }
  absl::StatusOr<RigidRegistration> registration =
      RegisterPanoramaPair(*query, *query_depth, *matched, *matched_depth,
                           verification.inlier_matches, options.detection.registration);
  if (!registration.ok()) {
    why_not = std::string(registration.status().message());
    return std::nullopt;
  }
  why_not = MetricPoseProblem(*registration, verification.heading_change_rad,
                              options.verifier.heading_tolerance_rad);
  if (!why_not.empty()) return std::nullopt;
  Reregistration out;
  GraphEdge& edge = out.edge;
  edge.from = closure.matched;
  edge.to = closure.query;
  edge.kind = EdgeKind::kLoop;
  edge.T_from_to = registration->planar;
  edge.T_from_to.theta = WrapAngle(edge.T_from_to.theta);
  // As the detector's metric closures: the registration's sigmas.
  const std::array<double, 9>& c = registration->covariance;
  edge.variance = std::sqrt(std::max(c[0], c[4]));
  edge.theta_sigma = std::sqrt(c[8]);
  out.detail = absl::StrFormat(
      "re-registered: metric pose (%.3f, %.3f, %.3f) from %d inliers, sigma %.3f m (%s)",
      edge.T_from_to.x, edge.T_from_to.y, edge.T_from_to.theta, verification.inliers, edge.variance,
      registration->reason);
  return out;
}

}  // namespace loopmap::engine_internal
