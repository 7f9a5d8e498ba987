#include "bench/log_log_svg.h"

#include <string>

#include "gtest/gtest.h"

namespace loopmap {
namespace {

int Count(const std::string& text, const std::string& what) {
  int n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

TEST(LogLogSvgTest, DrawsEverySeriesWithItsPointsGridAndLegend) {
  SvgPanel panel{"latency",
                 "nodes",
                 "ms",
                 {{"indexed", "#1f77b4", {{1e3, 0.05}, {1e4, 0.2}, {1e5, 0.9}}},
                  {"brute force", "#d62728", {{1e3, 2.5}, {1e4, 28}, {1e5, -1}}}}};
  const std::string svg = LogLogSvg({panel, panel});
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  EXPECT_NE(svg.find(R"(width="840")"), std::string::npos);  // Two panels side by side.
  EXPECT_EQ(Count(svg, "<polyline"), 4);
  EXPECT_EQ(Count(svg, "<circle"), 2 * 5);  // The non-positive point is skipped.
  EXPECT_EQ(Count(svg, ">brute force<"), 2);
  // Decades 10^3..10^5 on x and 10^-2..10^2 on y, each labelled.
  EXPECT_EQ(Count(svg, R"(text-anchor="middle">1000<)"), 2);
  EXPECT_EQ(Count(svg, R"(text-anchor="end">0.01<)"), 2);
  EXPECT_EQ(Count(svg, R"(text-anchor="end">100<)"), 2);
}

}  // namespace
}  // namespace loopmap
