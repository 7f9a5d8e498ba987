#include "core/verification/panorama_registration.h"

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "core/panorama.h"
#include "core/types.h"
#include "gtest/gtest.h"

namespace loopmap {
namespace {

constexpr int kWidth = 320;
constexpr double kRoomX = 10.0, kRoomY = 8.0;  // A rectangular room, corner at the origin.

// Range from `at` along world bearing `angle` to the room's walls.
double RayToWall(const Pose2& at, double angle) {
  const double dx = std::cos(angle), dy = std::sin(angle);
  double t = std::numeric_limits<double>::infinity();
  if (dx > 1e-12) t = std::min(t, (kRoomX - at.x) / dx);
  if (dx < -1e-12) t = std::min(t, -at.x / dx);
  if (dy > 1e-12) t = std::min(t, (kRoomY - at.y) / dy);
  if (dy < -1e-12) t = std::min(t, -at.y / dy);
  return t;
}

// The panorama's per-column depth from `at`, as the simulator renders it.
std::vector<float> RenderDepth(const Pose2& at) {
  std::vector<float> depth(kWidth);
  for (int u = 0; u < kWidth; ++u) {
    depth[static_cast<size_t>(u)] =
        static_cast<float>(RayToWall(at, at.theta + PanoramaBearing(u, kWidth)));
  }
  return depth;
}

// The column a world point is seen at from `at` (inverse of PanoramaBearing).
float ColumnOf(const Pose2& at, double wx, double wy) {
  const double bearing = WrapAngle(std::atan2(wy - at.y, wx - at.x) - at.theta);
  double u = (std::numbers::pi - bearing) * kWidth / (2 * std::numbers::pi) - 0.5;
  if (u < 0) u += kWidth;
  return static_cast<float>(u);
}

// Two panoramas of the room with features on its walls, matched one to one,
// and a share of the matches replaced by wrong pairs.
struct Pair {
  ImageFeatures query, candidate;
  std::vector<float> query_depth, candidate_depth;
  std::vector<FeatureMatch> matches;
};

Pair MakePair(const Pose2& query_pose, const Pose2& candidate_pose, int n, double wrong_share) {
  Pair p;
  p.query.image_width = p.candidate.image_width = kWidth;
  p.query.image_height = p.candidate.image_height = 64;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> along(0.05, 0.95), unit(0, 1);
  for (int k = 0; k < n; ++k) {
    // A point on one of the four walls.
    const int wall = k % 4;
    const double a = along(rng);
    const double wx = wall == 0 ? a * kRoomX : wall == 1 ? kRoomX : wall == 2 ? a * kRoomX : 0.0;
    const double wy = wall == 0 ? 0.0 : wall == 1 ? a * kRoomY : wall == 2 ? kRoomY : a * kRoomY;
    p.query.keypoints.push_back({ColumnOf(query_pose, wx, wy), 30.0f});
    p.candidate.keypoints.push_back({ColumnOf(candidate_pose, wx, wy), 30.0f});
  }
  std::uniform_int_distribution<int> any(0, n - 1);
  for (int k = 0; k < n; ++k) {
    p.matches.push_back({k, unit(rng) < wrong_share ? any(rng) : k, 10.0f});
  }
  p.query_depth = RenderDepth(query_pose);
  p.candidate_depth = RenderDepth(candidate_pose);
  return p;
}

TEST(PanoramaRegistrationTest, RecoversTheRelativePoseFromDepthAndColumns) {
  const Pose2 candidate{4.0, 3.0, 0.2};
  const Pose2 query{5.1, 2.4, 0.9};  // 1.25 m away, turned 0.7 rad.
  const Pair p = MakePair(query, candidate, 120, 0.3);
  absl::StatusOr<RigidRegistration> r =
      RegisterPanoramaPair(p.query, p.query_depth, p.candidate, p.candidate_depth, p.matches);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_TRUE(r->accepted) << r->reason;
  const Pose2 truth = Compose(Inverse(candidate), query);  // T_candidate_query.
  EXPECT_NEAR(r->planar.x, truth.x, 0.05);
  EXPECT_NEAR(r->planar.y, truth.y, 0.05);
  EXPECT_NEAR(WrapAngle(r->planar.theta - truth.theta), 0.0, 0.01);
  EXPECT_NEAR(r->R(2, 2), 1.0, 1e-9);  // Planar points give a rotation about z.
  // The covariance is the fit's own: small but not the floor on every axis.
  EXPECT_GT(r->covariance[0], 0.0);
  EXPECT_LT(std::sqrt(r->covariance[0]), 0.1);
  EXPECT_LT(std::sqrt(r->covariance[8]), 0.02);
  // Wrong matches are not inliers (a few land near their true point by chance).
  EXPECT_LE(r->inliers, 120);
  EXPECT_GE(r->inliers, 70);
}

TEST(PanoramaRegistrationTest, FewUsableMatchesIsARejectionNotAnError) {
  const Pair p = MakePair({5, 4, 0}, {5.5, 4, 0}, 8, 0.0);
  absl::StatusOr<RigidRegistration> r =
      RegisterPanoramaPair(p.query, p.query_depth, p.candidate, p.candidate_depth, p.matches);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_FALSE(r->accepted);
  EXPECT_NE(r->reason.find("8 of 8 matches had depth"), std::string::npos) << r->reason;
}

TEST(PanoramaRegistrationTest, KeypointsWithoutADepthOrOnADepthEdgeHaveNoPoint) {
  std::vector<float> depth(kWidth, 4.0f);
  const PanoramaRegistrationOptions options;
  ASSERT_TRUE(PanoramaPoint({10.0f, 5.0f}, kWidth, depth, options).has_value());
  // Straight ahead is the centre column: bearing 0, the point on +x.
  const auto ahead = PanoramaPoint({kWidth / 2.0f - 0.5f, 5.0f}, kWidth, depth, options);
  ASSERT_TRUE(ahead.has_value());
  EXPECT_NEAR(ahead->x(), 4.0, 1e-6);
  EXPECT_NEAR(ahead->y(), 0.0, 0.05);
  depth[11] = 0.0f;  // No return.
  EXPECT_FALSE(PanoramaPoint({11.0f, 5.0f}, kWidth, depth, options).has_value());
  depth[11] = 4.0f;
  depth[21] = 6.0f;  // Column 20 sits on a depth edge.
  EXPECT_FALSE(PanoramaPoint({20.0f, 5.0f}, kWidth, depth, options).has_value());
  // The panorama wraps: column 0 neighbours column W - 1.
  depth[kWidth - 1] = 9.0f;
  EXPECT_FALSE(PanoramaPoint({0.0f, 5.0f}, kWidth, depth, options).has_value());
}

TEST(PanoramaRegistrationTest, AMetricPoseMustBeAcceptedAndAgreeWithTheColumnShift) {
  RigidRegistration r;
  r.accepted = true;
  r.planar = {0.3, -0.1, 0.50};
  EXPECT_EQ(MetricPoseProblem(r, 0.45, 0.1), "");
  // The same rotation across the wrap at +-pi.
  r.planar.theta = -3.10;
  EXPECT_EQ(MetricPoseProblem(r, 3.14, 0.1), "");
  EXPECT_NE(MetricPoseProblem(r, 2.9, 0.1).find("disagrees with the column shift"),
            std::string::npos);
  r.accepted = false;
  r.reason = "rejected: 5 inliers of 9";
  EXPECT_EQ(MetricPoseProblem(r, -3.10, 0.1), "registration rejected: 5 inliers of 9");
}

TEST(PanoramaRegistrationTest, BadInputNamesTheField) {
  Pair p = MakePair({5, 4, 0}, {5.5, 4, 0}, 40, 0.0);
  p.query_depth.pop_back();
  absl::StatusOr<RigidRegistration> r =
      RegisterPanoramaPair(p.query, p.query_depth, p.candidate, p.candidate_depth, p.matches);
  ASSERT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("query depth has 319 values"), std::string::npos)
      << r.status();

  p = MakePair({5, 4, 0}, {5.5, 4, 0}, 40, 0.0);
  p.matches[2].candidate_index = 40;
  r = RegisterPanoramaPair(p.query, p.query_depth, p.candidate, p.candidate_depth, p.matches);
  ASSERT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("matches[2]"), std::string::npos) << r.status();

  PanoramaRegistrationOptions options;
  options.max_depth_step_m = 0;
  r = RegisterPanoramaPair(p.query, p.query_depth, p.candidate, p.candidate_depth, {}, options);
  ASSERT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("max_depth_step_m"), std::string::npos) << r.status();
}

}  // namespace
}  // namespace loopmap
