#include "client/sim/route.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <utility>

#include "absl/strings/str_cat.h"

namespace loopmap::sim {
namespace {

constexpr double kMaxTurnRad = 170.0 * std::numbers::pi / 180.0;

// Pose after moving `s` along a piece of constant curvature from `start`.
Pose2 Advance(const Pose2& start, double curvature, double s) {
  if (std::abs(curvature) < 1e-12) {
    return {start.x + s * std::cos(start.theta), start.y + s * std::sin(start.theta), start.theta};
  }
  const double h1 = start.theta + curvature * s;
  return {start.x + (std::sin(h1) - std::sin(start.theta)) / curvature,
          start.y - (std::cos(h1) - std::cos(start.theta)) / curvature, WrapAngle(h1)};
}

}  // namespace

Route::Route(std::vector<Piece> pieces) : pieces_(std::move(pieces)) {
  if (!pieces_.empty()) length_m_ = pieces_.back().s_start + pieces_.back().length;
}

absl::StatusOr<Route> Route::FromWaypoints(const std::vector<Point2>& waypoints,
                                           double corner_radius_m, int laps) {
  if (waypoints.size() < 2) {
    return absl::InvalidArgumentError(
        absl::StrCat("route needs at least 2 waypoints, got ", waypoints.size()));
  }
  if (laps < 1) return absl::InvalidArgumentError(absl::StrCat("route laps ", laps, " < 1"));
  if (!(corner_radius_m >= 0.0)) {
    return absl::InvalidArgumentError("route corner radius must be >= 0");
  }
  if (laps > 1 && Distance(Pose2{waypoints.front().x, waypoints.front().y},
                           Pose2{waypoints.back().x, waypoints.back().y}) > 1e-9) {
    return absl::InvalidArgumentError("a route driven more than one lap must end at its start");
  }
  std::vector<Point2> points = waypoints;
  for (int lap = 1; lap < laps; ++lap)
    points.insert(points.end(), waypoints.begin() + 1, waypoints.end());

  const size_t n = points.size();
  std::vector<double> heading(n - 1), length(n - 1);
  for (size_t i = 0; i + 1 < n; ++i) {
    length[i] = std::hypot(points[i + 1].x - points[i].x, points[i + 1].y - points[i].y);
    if (length[i] < 1e-6) {
      return absl::InvalidArgumentError(
          absl::StrCat("route waypoints ", i, " and ", i + 1, " coincide"));
    }
    heading[i] = std::atan2(points[i + 1].y - points[i].y, points[i + 1].x - points[i].x);
  }
  // Tangent length cut from each side of corner i (between segments i-1, i).
  std::vector<double> turn(n, 0.0), cut(n, 0.0);
  for (size_t i = 1; i + 1 < n; ++i) {
    turn[i] = WrapAngle(heading[i] - heading[i - 1]);
    if (std::abs(turn[i]) > kMaxTurnRad) {
      return absl::InvalidArgumentError(
          absl::StrCat("route turns by more than 170 degrees at waypoint ", i));
    }
    cut[i] = corner_radius_m * std::tan(std::abs(turn[i]) / 2.0);
  }
  std::vector<Piece> pieces;
  double s = 0.0;
  Pose2 pose{points[0].x, points[0].y, heading[0]};
  for (size_t i = 0; i + 1 < n; ++i) {
    const double straight = length[i] - cut[i] - cut[i + 1];
    if (straight < -1e-9) {
      return absl::InvalidArgumentError(absl::StrCat("route corner arcs of radius ",
                                                     corner_radius_m, " do not fit on segment ", i,
                                                     " (", length[i], " m)"));
    }
    if (straight > 1e-9) {
      pieces.push_back({s, pose, straight, 0.0});
      s += straight;
      pose = Advance(pose, 0.0, straight);
    }
    const double turn_next = turn[i + 1];
    if (std::abs(turn_next) > 1e-12 && corner_radius_m > 0.0) {
      const double arc = corner_radius_m * std::abs(turn_next);
      const double curvature = std::copysign(1.0 / corner_radius_m, turn_next);
      pieces.push_back({s, pose, arc, curvature});
      s += arc;
      pose = Advance(pose, curvature, arc);
    }
    // Re-anchor on the exact geometry so rounding does not accumulate.
    if (i + 2 < n) {
      pose = {points[i + 1].x + cut[i + 1] * std::cos(heading[i + 1]),
              points[i + 1].y + cut[i + 1] * std::sin(heading[i + 1]), heading[i + 1]};
    }
  }
  return Route(std::move(pieces));
}

Pose2 Route::PoseAt(double s_m) const {
  s_m = std::clamp(s_m, 0.0, length_m_);
  // Last piece starting at or before s_m.
  auto it = std::upper_bound(pieces_.begin(), pieces_.end(), s_m,
                             [](double s, const Piece& p) { return s < p.s_start; });
  const Piece& piece = *(it == pieces_.begin() ? it : std::prev(it));
  return Advance(piece.start, piece.curvature, std::min(s_m - piece.s_start, piece.length));
}

}  // namespace loopmap::sim
