#include "client/sim/world.h"

#include <cmath>
#include <map>
#include <numbers>
#include <set>

#include "client/sim/route.h"
#include "gtest/gtest.h"

namespace loopmap::sim {
namespace {

TEST(WorldTest, RaycastFindsTheNearestWallWithItsTextureCoordinate) {
  World world("test");
  ASSERT_TRUE(world.AddWall({2, -1}, {2, 3}, 1).ok());
  ASSERT_TRUE(world.AddWall({5, -1}, {5, 3}, 2).ok());
  const std::optional<RayHit> hit = world.Raycast({0, 0}, 0.0, 100.0);
  ASSERT_TRUE(hit.has_value());
  EXPECT_EQ(hit->wall_index, 0);
  EXPECT_NEAR(hit->distance_m, 2.0, 1e-12);
  EXPECT_NEAR(hit->s_m, 1.0, 1e-12);  // From a = (2, -1) up to y = 0.
  EXPECT_NEAR(hit->cos_incidence, 1.0, 1e-12);

  // 45 degrees: hits x = 2 at y = 2, at range 2*sqrt(2), obliquely.
  const std::optional<RayHit> oblique = world.Raycast({0, 0}, std::numbers::pi / 4, 100.0);
  ASSERT_TRUE(oblique.has_value());
  EXPECT_NEAR(oblique->distance_m, 2.0 * std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(oblique->s_m, 3.0, 1e-12);
  EXPECT_NEAR(oblique->cos_incidence, std::sqrt(0.5), 1e-12);
}

TEST(WorldTest, RaycastMissesWallsBehindBeyondRangeOrBesideTheRay) {
  World world("test");
  ASSERT_TRUE(world.AddWall({2, -1}, {2, 1}, 1).ok());
  EXPECT_FALSE(world.Raycast({0, 0}, std::numbers::pi, 100.0).has_value());
  EXPECT_FALSE(world.Raycast({0, 0}, 0.0, 1.5).has_value());
  EXPECT_FALSE(world.Raycast({0, 0}, std::numbers::pi / 2, 100.0).has_value());
  EXPECT_FALSE(world.Raycast({0, 5}, 0.0, 100.0).has_value());
}

TEST(WorldTest, RejectsDegenerateWalls) {
  World world("test");
  EXPECT_EQ(world.AddWall({1, 1}, {1, 1.001}, 1).code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(world.AddWall({1, 1}, {NAN, 2}, 1).code(), absl::StatusCode::kInvalidArgument);
  EXPECT_TRUE(world.walls().empty());
}

TEST(WorldTest, SameTextureIdLooksTheSameInEveryWorld) {
  World a("a"), b("b");
  ASSERT_TRUE(a.AddWall({0, 0}, {1, 0}, 17).ok());
  ASSERT_TRUE(b.AddWall({5, 5}, {9, 5}, 17).ok());
  const cv::Vec3f pa = a.texture(17).Sample(0.4, 1.1, 0.01);
  const cv::Vec3f pb = b.texture(17).Sample(0.4, 1.1, 0.01);
  for (int c = 0; c < 3; ++c) EXPECT_EQ(pa[c], pb[c]);
}

TEST(MakeWorldTest, UnknownNameIsNotFound) {
  EXPECT_EQ(MakeWorld("nowhere").status().code(), absl::StatusCode::kNotFound);
}

class NamedWorldTest : public ::testing::TestWithParam<std::string> {};

TEST_P(NamedWorldTest, IsLargeAndRouteStartsAtOriginFacingPlusX) {
  absl::StatusOr<World> world = MakeWorld(GetParam());
  ASSERT_TRUE(world.ok()) << world.status();
  const auto [lo, hi] = world->Bounds();
  EXPECT_GE(hi.x - lo.x, 12.0);
  EXPECT_GE(hi.y - lo.y, 3.0);  // aliased-near is two 1.5 m corridors.
  absl::StatusOr<Route> route =
      Route::FromWaypoints(world->route_waypoints(), world->route_corner_radius_m());
  ASSERT_TRUE(route.ok()) << route.status();
  EXPECT_EQ(route->PoseAt(0.0), (Pose2{0.0, 0.0, 0.0}));
  EXPECT_GE(route->length_m(), 25.0);
  EXPECT_LE(route->length_m(), 100.0);
}

TEST_P(NamedWorldTest, RouteKeepsClearOfWalls) {
  absl::StatusOr<World> world = MakeWorld(GetParam());
  ASSERT_TRUE(world.ok());
  absl::StatusOr<Route> route =
      Route::FromWaypoints(world->route_waypoints(), world->route_corner_radius_m());
  ASSERT_TRUE(route.ok());
  double closest = 1e9;
  for (double s = 0.0; s <= route->length_m(); s += 0.25) {
    const Pose2 p = route->PoseAt(s);
    for (int k = 0; k < 72; ++k) {
      const std::optional<RayHit> hit = world->Raycast({p.x, p.y}, k * std::numbers::pi / 36, 100);
      ASSERT_TRUE(hit.has_value()) << "the world must be closed: open at s = " << s;
      closest = std::min(closest, hit->distance_m);
    }
  }
  // Corridors are 3 m wide (1.5 m in aliased-near), the route on their centre
  // lines.
  EXPECT_GT(closest, 0.7);
}

INSTANTIATE_TEST_SUITE_P(AllWorlds, NamedWorldTest, ::testing::ValuesIn(WorldNames()));

TEST(MakeWorldTest, AliasedRepeatsTexturesInDifferentPlacesAndLoopDoesNot) {
  for (const std::string name : {"loop", "aliased"}) {
    absl::StatusOr<World> world = MakeWorld(name);
    ASSERT_TRUE(world.ok());
    std::map<int, int> uses;
    for (const Wall& w : world->walls()) ++uses[w.texture_id];
    int repeated = 0;
    for (const auto& [id, n] : uses) repeated += n > 1;
    if (name == "loop") {
      EXPECT_EQ(repeated, 0);
    } else {
      EXPECT_GE(repeated, 10);
    }
  }
}

}  // namespace
}  // namespace loopmap::sim
