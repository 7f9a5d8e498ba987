#include "client/datasets/keyframe_selector.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "absl/strings/str_cat.h"

namespace loopmap {

absl::Status KeyframeSelectorOptions::Validate() const {
  if (!(std::isfinite(min_translation_m) && min_translation_m > 0.0 &&
        std::isfinite(min_rotation_rad) && min_rotation_rad > 0.0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("KeyframeSelectorOptions thresholds must be finite and > 0, got ",
                     min_translation_m, " m and ", min_rotation_rad, " rad"));
  }
  return absl::OkStatus();
}

KeyframeSelector::KeyframeSelector(const KeyframeSelectorOptions& options) : options_(options) {
  if (absl::Status s = options_.Validate(); !s.ok()) {
    std::fprintf(stderr, "KeyframeSelector: %s\n", s.ToString().c_str());
    std::abort();
  }
}

bool KeyframeSelector::Offer(const Pose2& T_odom_robot) {
  if (last_keyframe_.has_value()) {
    const Pose2 T_last_current = Between(*last_keyframe_, T_odom_robot);
    if (std::hypot(T_last_current.x, T_last_current.y) < options_.min_translation_m &&
        std::abs(T_last_current.theta) < options_.min_rotation_rad) {
      return false;
    }
  }
  last_keyframe_ = T_odom_robot;
  return true;
}

std::vector<size_t> SelectKeyframes(const std::vector<Pose2>& T_odom_robot,
                                    const KeyframeSelectorOptions& options) {
  KeyframeSelector selector(options);
  std::vector<size_t> keyframes;
  for (size_t i = 0; i < T_odom_robot.size(); ++i) {
    if (selector.Offer(T_odom_robot[i])) keyframes.push_back(i);
  }
  return keyframes;
}

}  // namespace loopmap
