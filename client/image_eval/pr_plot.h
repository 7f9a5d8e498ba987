// DrawPrCurves: a precision-recall chart (OpenCV drawing), one coloured curve
// per method and a legend, for eval reports. Pure; thread-safe.
#ifndef LOOPMAP_CLIENT_IMAGE_EVAL_PR_PLOT_H_
#define LOOPMAP_CLIENT_IMAGE_EVAL_PR_PLOT_H_

#include <string>
#include <vector>

#include "client/image_eval/pr_metrics.h"
#include "opencv2/core/mat.hpp"

namespace loopmap {

struct PrCurve {
  std::string label;  // Legend text, e.g. "bow_pipeline AP 0.95".
  std::vector<PrPoint> points;
};

// An 8-bit BGR image of `width` x `height` (at least 200 x 150) with recall on
// x and precision on y, both [0, 1].
cv::Mat DrawPrCurves(const std::vector<PrCurve>& curves, const std::string& title, int width = 800,
                     int height = 600);

}  // namespace loopmap

#endif  // LOOPMAP_CLIENT_IMAGE_EVAL_PR_PLOT_H_
