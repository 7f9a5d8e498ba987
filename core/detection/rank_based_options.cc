#include "core/detection/rank_based_options.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace loopmap {

absl::Status RankBasedOptions::Validate() const {
  if (top_s < 1) return absl::InvalidArgumentError("rank_based.top_s must be >= 1");
  if (!std::isfinite(max_appearance_score)) {
    return absl::InvalidArgumentError("rank_based.max_appearance_score must be finite");
  }
  if (!(recent_exclusion_m >= 0)) {
    return absl::InvalidArgumentError("rank_based.recent_exclusion_m must be >= 0");
  }
  if (!(gate_variance_scale > 0) || !(gate_min_radius_m >= 0)) {
    return absl::InvalidArgumentError(
        "rank_based.gate_variance_scale must be > 0 and gate_min_radius_m >= 0");
  }
  if (min_inliers < 1) return absl::InvalidArgumentError("rank_based.min_inliers must be >= 1");
  if (!(max_selection_distance_m > 0)) {
    return absl::InvalidArgumentError("rank_based.max_selection_distance_m must be > 0");
  }
  if (!(closure_position_sigma_m > 0) || !(non_panoramic_heading_sigma_rad > 0)) {
    return absl::InvalidArgumentError("rank_based closure sigmas must be > 0");
  }
  if (metric_min_inliers < 0) {
    return absl::InvalidArgumentError("rank_based.metric_min_inliers must be >= 0");
  }
  if (absl::Status s = registration.Validate(); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("rank_based.registration: ", s.message()));
  }
  return absl::OkStatus();
}

std::vector<AuditThreshold> RankBasedOptions::Thresholds() const {
  return {{"top_s", int64_t{top_s}},
          {"max_appearance_score", max_appearance_score},
          {"recent_exclusion_m", recent_exclusion_m},
          {"gate_variance_scale", gate_variance_scale},
          {"gate_min_radius_m", gate_min_radius_m},
          {"min_inliers", int64_t{min_inliers}},
          {"max_selection_distance_m", max_selection_distance_m}};
}

}  // namespace loopmap
