#include "bench/log_log_svg.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/strings/str_format.h"

namespace loopmap {
namespace {

constexpr double kWidth = 420, kHeight = 320, kLeft = 60, kRight = 130, kTop = 30, kBottom = 45;

std::string Panel(const SvgPanel& panel, double x0) {
  double lx0 = std::numeric_limits<double>::infinity(), lx1 = -lx0, ly0 = lx0, ly1 = -lx0;
  for (const SvgSeries& s : panel.series) {
    for (const auto& [x, y] : s.points) {
      if (x <= 0 || y <= 0) continue;
      lx0 = std::min(lx0, std::floor(std::log10(x)));
      lx1 = std::max(lx1, std::ceil(std::log10(x)));
      ly0 = std::min(ly0, std::floor(std::log10(y)));
      ly1 = std::max(ly1, std::ceil(std::log10(y)));
    }
  }
  if (!(lx1 > lx0)) lx0 = 0, lx1 = 1;
  if (!(ly1 > ly0)) ly0 = 0, ly1 = 1;
  const double w = kWidth - kLeft - kRight, h = kHeight - kTop - kBottom;
  const auto px = [&](double x) { return x0 + kLeft + (std::log10(x) - lx0) / (lx1 - lx0) * w; };
  const auto py = [&](double y) { return kTop + h - (std::log10(y) - ly0) / (ly1 - ly0) * h; };
  std::string out =
      absl::StrFormat(R"(<text x="%.0f" y="18" font-size="13" font-weight="bold">%s</text>)"
                      "\n",
                      x0 + kLeft, panel.title);
  // A grid line from (x1, y1) to (x2, y2) labelled at (tx, ty).
  const auto grid = [&](double x1, double y1, double x2, double y2, double tx, double ty,
                        const char* anchor, double label) {
    absl::StrAppendFormat(&out,
                          R"(<line x1="%.1f" y1="%.1f" x2="%.1f" y2="%.1f" stroke="#ddd"/>)"
                          R"(<text x="%.1f" y="%.1f" font-size="10" text-anchor="%s">%g</text>)"
                          "\n",
                          x1, y1, x2, y2, tx, ty, anchor, label);
  };
  for (double d = lx0; d <= lx1; ++d) {
    const double x = px(std::pow(10, d));
    grid(x, kTop, x, kTop + h, x, kTop + h + 14, "middle", std::pow(10, d));
  }
  for (double d = ly0; d <= ly1; ++d) {
    const double y = py(std::pow(10, d));
    grid(x0 + kLeft, y, x0 + kLeft + w, y, x0 + kLeft - 4, y + 3, "end", std::pow(10, d));
  }
  absl::StrAppendFormat(&out,
                        R"(<text x="%.1f" y="%.1f" font-size="11" text-anchor="middle">%s</text>)"
                        R"(<text x="%.1f" y="%.1f" font-size="11" text-anchor="middle" )"
                        R"svg(transform="rotate(-90 %.1f %.1f)">%s</text>)svg"
                        "\n",
                        x0 + kLeft + w / 2, kHeight - 8, panel.x_label, x0 + 16, kTop + h / 2,
                        x0 + 16, kTop + h / 2, panel.y_label);
  double legend_y = kTop + 10;
  for (const SvgSeries& s : panel.series) {
    std::string path;
    for (const auto& [x, y] : s.points) {
      if (x <= 0 || y <= 0) continue;
      absl::StrAppendFormat(&path, "%.1f,%.1f ", px(x), py(y));
      absl::StrAppendFormat(&out, R"(<circle cx="%.1f" cy="%.1f" r="3" fill="%s"/>)", px(x), py(y),
                            s.colour);
    }
    absl::StrAppendFormat(&out,
                          R"(<polyline points="%s" fill="none" stroke="%s" stroke-width="2"/>)"
                          R"(<text x="%.1f" y="%.1f" font-size="11" fill="%s">%s</text>)"
                          "\n",
                          path, s.colour, x0 + kLeft + w + 8, legend_y, s.colour, s.name);
    legend_y += 16;
  }
  return out;
}

}  // namespace

std::string LogLogSvg(const std::vector<SvgPanel>& panels) {
  std::string out = absl::StrFormat(
      R"(<svg xmlns="http://www.w3.org/2000/svg" width="%.0f" height="%.0f" )"
      R"(font-family="sans-serif"><rect width="100%%" height="100%%" fill="white"/>)"
      "\n",
      kWidth * static_cast<double>(panels.size()), kHeight);
  for (size_t i = 0; i < panels.size(); ++i)
    out += Panel(panels[i], kWidth * static_cast<double>(i));
  return out + "</svg>\n";
}

}  // namespace loopmap
