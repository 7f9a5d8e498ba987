// KeyframeSelector: picks keyframes from a stream of odometry poses, one every
// `min_translation_m` metres or `min_rotation_rad` radians of odometry motion
// since the last keyframe (whichever comes first). The first pose offered is
// always a keyframe. Motion is measured as Between(last keyframe, current), so
// it is the net displacement, not the path length: a robot that jitters in
// place adds no keyframes.
//
// Defaults 0.5 m / 0.35 rad (20 degrees): at a 1-degree, 180-degree laser this
// keeps consecutive keyframes overlapping by > 80 % of their beams while
// thinning the 910 intel scans to a few hundred keyframes.
//
// Thread-safety: a KeyframeSelector is a single-writer value; SelectKeyframes
// is pure.
#ifndef LOOPMAP_CLIENT_DATASETS_KEYFRAME_SELECTOR_H_
#define LOOPMAP_CLIENT_DATASETS_KEYFRAME_SELECTOR_H_

#include <cstddef>
#include <optional>
#include <vector>

#include "absl/status/status.h"
#include "core/types.h"

namespace loopmap {

struct KeyframeSelectorOptions {
  // Default 0.5 m. Smaller gives more keyframes (more revisits found, more
  // nodes to search); larger leaves gaps a revisit can fall into.
  double min_translation_m = 0.5;
  // Default 0.35 rad. A turn in place makes a keyframe after this much
  // heading change, so corners are covered from several headings.
  double min_rotation_rad = 0.35;

  // INVALID_ARGUMENT unless both thresholds are finite and > 0.
  absl::Status Validate() const;
};

class KeyframeSelector {
 public:
  // `options` must pass Validate() (programmer error otherwise, aborts).
  explicit KeyframeSelector(const KeyframeSelectorOptions& options = {});

  // True if `T_odom_robot` starts a new keyframe; it then becomes the
  // reference for the next decision.
  bool Offer(const Pose2& T_odom_robot);

 private:
  KeyframeSelectorOptions options_;
  std::optional<Pose2> last_keyframe_;
};

// The indices of `poses` that KeyframeSelector accepts, ascending.
std::vector<size_t> SelectKeyframes(const std::vector<Pose2>& T_odom_robot,
                                    const KeyframeSelectorOptions& options = {});

}  // namespace loopmap

#endif  // LOOPMAP_CLIENT_DATASETS_KEYFRAME_SELECTOR_H_
