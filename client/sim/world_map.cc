#include "client/sim/world_map.h"

#include <algorithm>
#include <cmath>

#include "opencv2/imgproc.hpp"

namespace loopmap::sim {

cv::Mat RenderWorldMap(const World& world, const std::vector<MapTrajectory>& trajectories,
                       const WorldMapOptions& options) {
  const double ppm = std::clamp(options.pixels_per_metre, 1.0, 400.0);
  // Named, not a structured binding: to_px below captures them, which clang
  // accepts for bindings only from version 16.
  const auto bounds = world.Bounds();
  Point2 lo = bounds.first, hi = bounds.second;
  if (world.walls().empty()) lo = hi = Point2{0.0, 0.0};
  for (const MapTrajectory& t : trajectories) {
    for (const Pose2& p : t.poses) {
      lo = {std::min(lo.x, p.x), std::min(lo.y, p.y)};
      hi = {std::max(hi.x, p.x), std::max(hi.y, p.y)};
    }
  }
  lo = {lo.x - options.margin_m, lo.y - options.margin_m};
  hi = {hi.x + options.margin_m, hi.y + options.margin_m};
  const int cols = std::max(1, static_cast<int>(std::ceil((hi.x - lo.x) * ppm)));
  const int rows = std::max(1, static_cast<int>(std::ceil((hi.y - lo.y) * ppm)));
  cv::Mat image(rows, cols, CV_8UC3, cv::Scalar(255, 255, 255));
  // Sub-pixel drawing (shift = 4) keeps thin trajectories smooth.
  constexpr int kShift = 4;
  auto to_px = [&](double x, double y) {
    return cv::Point(static_cast<int>(std::lround((x - lo.x) * ppm * (1 << kShift))),
                     static_cast<int>(std::lround((hi.y - y) * ppm * (1 << kShift))));
  };
  for (const Wall& w : world.walls()) {
    cv::line(image, to_px(w.a.x, w.a.y), to_px(w.b.x, w.b.y),
             world.texture(w.texture_id).MeanColour(), options.wall_thickness_px, cv::LINE_AA,
             kShift);
  }
  for (const MapTrajectory& t : trajectories) {
    if (t.poses.empty()) continue;
    std::vector<cv::Point> points;
    points.reserve(t.poses.size());
    for (const Pose2& p : t.poses) points.push_back(to_px(p.x, p.y));
    cv::polylines(image, points, /*isClosed=*/false, t.colour_bgr, options.trajectory_thickness_px,
                  cv::LINE_AA, kShift);
    cv::circle(image, points.front(), static_cast<int>(0.15 * ppm * (1 << kShift)), t.colour_bgr,
               cv::FILLED, cv::LINE_AA, kShift);
  }
  return image;
}

}  // namespace loopmap::sim
