#include "client/image_eval/pr_plot.h"

#include <algorithm>

#include "absl/strings/str_format.h"
#include "opencv2/imgproc.hpp"

namespace loopmap {

cv::Mat DrawPrCurves(const std::vector<PrCurve>& curves, const std::string& title, int width,
                     int height) {
  width = std::max(width, 200);
  height = std::max(height, 150);
  cv::Mat image(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  const int left = 60, right = 20, top = 40, bottom = 50;
  const int w = width - left - right, h = height - top - bottom;
  const auto to_pixel = [&](double recall, double precision) {
    return cv::Point(left + static_cast<int>(recall * w + 0.5),
                     top + static_cast<int>((1.0 - precision) * h + 0.5));
  };
  for (int i = 0; i <= 10; ++i) {
    const double v = i / 10.0;
    cv::line(image, to_pixel(v, 0), to_pixel(v, 1), cv::Scalar(225, 225, 225));
    cv::line(image, to_pixel(0, v), to_pixel(1, v), cv::Scalar(225, 225, 225));
    const std::string label = absl::StrFormat("%.1f", v);
    cv::putText(image, label, to_pixel(v, 0) + cv::Point(-10, 18), cv::FONT_HERSHEY_SIMPLEX, 0.4,
                cv::Scalar(0, 0, 0));
    cv::putText(image, label, to_pixel(0, v) + cv::Point(-30, 4), cv::FONT_HERSHEY_SIMPLEX, 0.4,
                cv::Scalar(0, 0, 0));
  }
  cv::rectangle(image, to_pixel(0, 1), to_pixel(1, 0), cv::Scalar(0, 0, 0));
  cv::putText(image, "recall", cv::Point(left + w / 2 - 20, height - 12), cv::FONT_HERSHEY_SIMPLEX,
              0.5, cv::Scalar(0, 0, 0));
  cv::putText(image, "precision", cv::Point(4, top - 10), cv::FONT_HERSHEY_SIMPLEX, 0.5,
              cv::Scalar(0, 0, 0));
  cv::putText(image, title, cv::Point(left + 60, top - 14), cv::FONT_HERSHEY_SIMPLEX, 0.55,
              cv::Scalar(0, 0, 0));
  // One distinct colour per method (BGR); curves beyond eight reuse them.
  static const cv::Scalar kColors[] = {{200, 0, 0},   {0, 0, 220},   {0, 150, 0},
                                       {0, 140, 255}, {160, 0, 160}, {120, 120, 0},
                                       {90, 90, 90},  {200, 120, 220}};
  for (size_t c = 0; c < curves.size(); ++c) {
    const cv::Scalar color = kColors[c % std::size(kColors)];
    std::vector<cv::Point> polyline = {to_pixel(0.0, 1.0)};
    for (const PrPoint& p : curves[c].points) polyline.push_back(to_pixel(p.recall, p.precision));
    cv::polylines(image, polyline, false, color, 2, cv::LINE_AA);
    const cv::Point legend(left + 12, top + h - 18 * static_cast<int>(curves.size() - c));
    cv::line(image, legend, legend + cv::Point(24, 0), color, 3);
    cv::putText(image, curves[c].label, legend + cv::Point(30, 4), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                cv::Scalar(0, 0, 0));
  }
  return image;
}

}  // namespace loopmap
