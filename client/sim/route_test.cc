#include "client/sim/route.h"

#include <cmath>
#include <numbers>

#include "gtest/gtest.h"

namespace loopmap::sim {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(RouteTest, StraightLineHasItsLengthAndEndpoints) {
  absl::StatusOr<Route> route = Route::FromWaypoints({{1, 1}, {4, 5}}, 1.0);
  ASSERT_TRUE(route.ok()) << route.status();
  EXPECT_NEAR(route->length_m(), 5.0, 1e-12);
  const Pose2 end = route->PoseAt(5.0);
  EXPECT_NEAR(end.x, 4.0, 1e-12);
  EXPECT_NEAR(end.y, 5.0, 1e-12);
  EXPECT_NEAR(end.theta, std::atan2(4.0, 3.0), 1e-12);
  EXPECT_EQ(route->PoseAt(-1.0), route->PoseAt(0.0));  // Clamped.
}

TEST(RouteTest, CornersBecomeArcsAndPathIsContinuousAndTangent) {
  const double r = 1.0;
  absl::StatusOr<Route> route = Route::FromWaypoints({{0, 0}, {10, 0}, {10, 6}, {0, 6}, {0, 0}}, r);
  ASSERT_TRUE(route.ok()) << route.status();
  // Three rounded corners, each saving 2r - pi r / 2.
  EXPECT_NEAR(route->length_m(), 32.0 - 3.0 * (2.0 * r - kPi * r / 2.0), 1e-9);
  const double eps = 1e-4;
  for (double s = 0.0; s + eps <= route->length_m(); s += 0.0937) {
    const Pose2 a = route->PoseAt(s), b = route->PoseAt(s + eps);
    EXPECT_NEAR(Distance(a, b), eps, 1e-7) << "s = " << s;  // Unit speed.
    const double direction = std::atan2(b.y - a.y, b.x - a.x);
    EXPECT_NEAR(WrapAngle(direction - a.theta), 0.0, 1e-3) << "s = " << s;
  }
  // Mid-arc of the first corner lies r (sqrt2 - 1) inside the corner.
  const double corner_arc_mid = (10.0 - r) + kPi * r / 4.0;
  const Pose2 mid = route->PoseAt(corner_arc_mid);
  EXPECT_NEAR(std::hypot(10.0 - mid.x, mid.y), r * (std::sqrt(2.0) - 1.0), 1e-9);
  EXPECT_NEAR(mid.theta, kPi / 4.0, 1e-9);
}

TEST(RouteTest, LapsRepeatAClosedRoute) {
  const std::vector<Point2> square = {{0, 0}, {4, 0}, {4, 4}, {0, 4}, {0, 0}};
  absl::StatusOr<Route> one = Route::FromWaypoints(square, 0.5, 1);
  absl::StatusOr<Route> two = Route::FromWaypoints(square, 0.5, 2);
  ASSERT_TRUE(one.ok() && two.ok());
  // The second lap also rounds the corner at the start.
  const double corner_saving = 2 * 0.5 - kPi * 0.5 / 2;
  EXPECT_NEAR(two->length_m(), 2 * one->length_m() - corner_saving, 1e-9);
  EXPECT_EQ(Route::FromWaypoints({{0, 0}, {4, 0}, {4, 4}}, 0.5, 2).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(RouteTest, RejectsBadWaypoints) {
  EXPECT_FALSE(Route::FromWaypoints({{0, 0}}, 1.0).ok());
  EXPECT_FALSE(Route::FromWaypoints({{0, 0}, {0, 0}, {1, 0}}, 1.0).ok());
  EXPECT_FALSE(Route::FromWaypoints({{0, 0}, {2, 0}, {0, 0}}, 0.0).ok());  // U-turn.
  // A 1 m arc needs 1 m on each side of a right angle.
  EXPECT_FALSE(Route::FromWaypoints({{0, 0}, {0.5, 0}, {0.5, 5}}, 1.0).ok());
  EXPECT_FALSE(Route::FromWaypoints({{0, 0}, {1, 0}}, 1.0, 0).ok());
}

}  // namespace
}  // namespace loopmap::sim
