#include "core/verification/panorama_registration.h"

#include <cmath>

#include "absl/strings/str_format.h"
#include "core/panorama.h"

namespace loopmap {
namespace {

absl::Status CheckDepth(const char* which, const ImageFeatures& features,
                        const std::vector<float>& depth) {
  if (static_cast<int>(depth.size()) != features.image_width) {
    return absl::InvalidArgumentError(
        absl::StrFormat("%s depth has %d values but the panorama has %d columns", which,
                        depth.size(), features.image_width));
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status PanoramaRegistrationOptions::Validate() const {
  const auto bad = [](const char* field, double value) {
    return absl::InvalidArgumentError(
        absl::StrFormat("PanoramaRegistrationOptions.%s is out of range: %g", field, value));
  };
  if (absl::Status s = rigid.Validate(); !s.ok()) return s;
  if (!(min_depth_m >= 0)) return bad("min_depth_m", min_depth_m);
  if (!(max_depth_m > min_depth_m)) return bad("max_depth_m", max_depth_m);
  if (!(max_depth_step_m > 0)) return bad("max_depth_step_m", max_depth_step_m);
  return absl::OkStatus();
}

std::optional<Eigen::Vector3d> PanoramaPoint(const FeaturePoint& keypoint, int image_width,
                                             const std::vector<float>& depth,
                                             const PanoramaRegistrationOptions& options) {
  const int w = image_width;
  if (w <= 0 || static_cast<int>(depth.size()) != w || !std::isfinite(keypoint.u)) {
    return std::nullopt;
  }
  // OpenCV puts pixel centres at integer coordinates: column u's centre is u.
  const int u = ((static_cast<int>(std::lround(keypoint.u)) % w) + w) % w;
  const double d = depth[static_cast<size_t>(u)];
  if (!std::isfinite(d) || d < options.min_depth_m || d > options.max_depth_m) return std::nullopt;
  // The panorama wraps: column 0's left neighbour is column w - 1.
  for (int du : {-1, 1}) {
    const double n = depth[static_cast<size_t>((u + du + w) % w)];
    if (!std::isfinite(n) || std::abs(n - d) > options.max_depth_step_m) return std::nullopt;
  }
  const double bearing = PanoramaBearing(keypoint.u, w);
  return Eigen::Vector3d(d * std::cos(bearing), d * std::sin(bearing), 0.0);
}

absl::StatusOr<RigidRegistration> RegisterPanoramaPair(const ImageFeatures& query,
                                                       const std::vector<float>& query_depth,
                                                       const ImageFeatures& candidate,
                                                       const std::vector<float>& candidate_depth,
                                                       const std::vector<FeatureMatch>& matches,
                                                       const PanoramaRegistrationOptions& options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  if (absl::Status s = CheckDepth("query", query, query_depth); !s.ok()) return s;
  if (absl::Status s = CheckDepth("candidate", candidate, candidate_depth); !s.ok()) return s;
  std::vector<Eigen::Vector3d> source, target;
  source.reserve(matches.size());
  target.reserve(matches.size());
  for (size_t k = 0; k < matches.size(); ++k) {
    const FeatureMatch& m = matches[k];
    if (m.query_index < 0 || static_cast<size_t>(m.query_index) >= query.keypoints.size() ||
        m.candidate_index < 0 ||
        static_cast<size_t>(m.candidate_index) >= candidate.keypoints.size()) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "matches[%d] (%d, %d) names a keypoint out of range (%d, %d)", k, m.query_index,
          m.candidate_index, query.keypoints.size(), candidate.keypoints.size()));
    }
    const std::optional<Eigen::Vector3d> q =
        PanoramaPoint(query.keypoints[static_cast<size_t>(m.query_index)], query.image_width,
                      query_depth, options);
    const std::optional<Eigen::Vector3d> c =
        PanoramaPoint(candidate.keypoints[static_cast<size_t>(m.candidate_index)],
                      candidate.image_width, candidate_depth, options);
    if (q && c) {
      source.push_back(*q);
      target.push_back(*c);
    }
  }
  absl::StatusOr<RigidRegistration> registration = RegisterPoints3d(source, target, options.rigid);
  if (registration.ok()) {
    registration->reason += absl::StrFormat(" (%d of %d matches had depth)",
                                            static_cast<int>(source.size()), matches.size());
  }
  return registration;
}

std::string MetricPoseProblem(const RigidRegistration& registration, double heading_change_rad,
                              double tolerance_rad) {
  if (!registration.accepted) return "registration " + registration.reason;
  if (std::abs(WrapAngle(registration.planar.theta - heading_change_rad)) > tolerance_rad) {
    return absl::StrFormat("registration yaw %.3f rad disagrees with the column shift's %.3f",
                           registration.planar.theta, heading_change_rad);
  }
  return "";
}

}  // namespace loopmap
