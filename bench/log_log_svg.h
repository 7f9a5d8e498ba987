// A log-log line chart as SVG text, for benchmark curves ("how does it grow
// with the map"): one panel, several named series, decades gridded. Pure.
#ifndef LOOPMAP_BENCH_LOG_LOG_SVG_H_
#define LOOPMAP_BENCH_LOG_LOG_SVG_H_

#include <string>
#include <utility>
#include <vector>

namespace loopmap {

struct SvgSeries {
  std::string name;
  std::string colour;                             // Any SVG colour, e.g. "#1f77b4".
  std::vector<std::pair<double, double>> points;  // (x, y), both > 0.
};

struct SvgPanel {
  std::string title, x_label, y_label;
  std::vector<SvgSeries> series;
};

// Panels side by side, each 420 x 320 px. Non-positive points are skipped.
std::string LogLogSvg(const std::vector<SvgPanel>& panels);

}  // namespace loopmap

#endif  // LOOPMAP_BENCH_LOG_LOG_SVG_H_
