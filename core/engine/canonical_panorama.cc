#include "core/engine/canonical_panorama.h"

#include <cmath>
#include <numbers>

namespace loopmap {

cv::Mat RollPanoramaToWorld(const cv::Mat& panorama, double theta_world_robot) {
  const int width = panorama.cols;
  if (width == 0) return panorama.clone();
  // Turning left by d moves landmarks right by d*W/(2*pi); undoing a heading
  // theta moves them left by the same amount.
  long shift = std::lround(-theta_world_robot * width / (2.0 * std::numbers::pi));
  shift = ((shift % width) + width) % width;
  cv::Mat out(panorama.size(), panorama.type());
  const int s = static_cast<int>(shift);
  if (s == 0) return panorama.clone();
  // Columns [0, W-s) move to [s, W); columns [W-s, W) wrap to [0, s).
  panorama.colRange(0, width - s).copyTo(out.colRange(s, width));
  panorama.colRange(width - s, width).copyTo(out.colRange(0, s));
  return out;
}

}  // namespace loopmap
