#include "core/verification/rigid/rigid_registration.h"

#include <cmath>
#include <random>

#include "Eigen/Geometry"
#include "gtest/gtest.h"

namespace loopmap {
namespace {

// A scene of n points in a 10 x 10 x 3 m room seen from two poses: target =
// R * source + t, with Gaussian noise and a share of the correspondences
// replaced by random points (wrong matches).
struct Scene {
  std::vector<Eigen::Vector3d> source, target;
  std::vector<bool> outlier;
};

Scene MakeScene(int n, double outlier_share, double noise_m, const Eigen::Matrix3d& R,
                const Eigen::Vector3d& t, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> room(-5, 5), height(0, 3), u(0, 1);
  std::normal_distribution<double> noise(0, noise_m);
  Scene s;
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d p(room(rng), room(rng), height(rng));
    s.source.push_back(p);
    const bool wrong = u(rng) < outlier_share;
    s.outlier.push_back(wrong);
    s.target.push_back(
        wrong ? Eigen::Vector3d(room(rng), room(rng), height(rng))
              : Eigen::Vector3d(R * p + t + Eigen::Vector3d(noise(rng), noise(rng), noise(rng))));
  }
  return s;
}

Eigen::Matrix3d Yaw(double yaw) {
  return Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).matrix();
}

TEST(RigidRegistrationTest, RecoversTheTransformDespiteFortyPercentWrongMatches) {
  const Eigen::Vector3d t(1.2, -0.5, 0.1);
  const Scene s = MakeScene(120, 0.4, 0.03, Yaw(0.3), t, 7);
  auto r = RegisterPoints3d(s.source, s.target);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_TRUE(r->accepted) << r->reason;
  EXPECT_NEAR(r->planar.x, 1.2, 0.02);
  EXPECT_NEAR(r->planar.y, -0.5, 0.02);
  EXPECT_NEAR(r->planar.theta, 0.3, 0.01);
  int true_inliers = 0, wrong_kept = 0;
  for (int k : r->inlier_indices) (s.outlier[static_cast<size_t>(k)] ? wrong_kept : true_inliers)++;
  int good = 0;
  for (bool o : s.outlier) good += !o;
  EXPECT_EQ(true_inliers, good);  // 3 sigma of noise is inside 0.2 m.
  EXPECT_LE(wrong_kept, 2);
  EXPECT_LT(r->rmse_m, 0.08);
  EXPECT_LT(r->iterations, 1000);  // Stopped by the adaptive bound.
}

TEST(RigidRegistrationTest, NoiseFreeInliersMatchEigensUmeyamaExactly) {
  const Scene s = MakeScene(30, 0.0, 0.0, Yaw(-1.1), Eigen::Vector3d(-3, 2, 0.4), 3);
  auto r = RegisterPoints3d(s.source, s.target);
  ASSERT_TRUE(r.ok() && r->accepted);
  EXPECT_EQ(r->inliers, 30);
  EXPECT_LT((r->R - Yaw(-1.1)).norm(), 1e-9);
  EXPECT_LT((r->t - Eigen::Vector3d(-3, 2, 0.4)).norm(), 1e-9);
  // A perfect fit still reports the floors, not zero uncertainty.
  EXPECT_NEAR(r->covariance[0], 0.02 * 0.02, 1e-12);
  EXPECT_NEAR(r->covariance[8], 0.005 * 0.005, 1e-12);
}

TEST(RigidRegistrationTest, CovarianceComesFromTheFitAndShrinksWithMorePoints) {
  RigidRegistrationOptions options;
  options.min_sigma_m = 0;
  options.min_sigma_rad = 0;
  auto few = RegisterPoints3d(MakeScene(20, 0, 0.05, Yaw(0.2), {1, 0, 0}, 5).source,
                              MakeScene(20, 0, 0.05, Yaw(0.2), {1, 0, 0}, 5).target, options);
  auto many = RegisterPoints3d(MakeScene(400, 0, 0.05, Yaw(0.2), {1, 0, 0}, 5).source,
                               MakeScene(400, 0, 0.05, Yaw(0.2), {1, 0, 0}, 5).target, options);
  ASSERT_TRUE(few.ok() && many.ok() && few->accepted && many->accepted);
  EXPECT_GT(few->covariance[0], 4 * many->covariance[0]);
  EXPECT_GT(few->covariance[8], 4 * many->covariance[8]);
  // About sigma^2 / n for the translation: 0.05^2 / 400.
  EXPECT_NEAR(many->covariance[0], 0.05 * 0.05 / 400, 0.5 * 0.05 * 0.05 / 400);
}

// Planar points (z = 0, as panoramas with per-column depth give them): the
// noise is estimated from two residual components per point, so the
// translation variance is sigma^2 / n, not 2/3 of it.
TEST(RigidRegistrationTest, PlanarPointsEstimateTheirNoiseFromTwoComponents) {
  RigidRegistrationOptions options;
  options.min_sigma_m = 0;
  options.min_sigma_rad = 0;
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> room(-5, 5);
  std::normal_distribution<double> noise(0, 0.05);
  const Eigen::Matrix3d R = Yaw(0.4);
  const Eigen::Vector3d t(0.7, -0.3, 0);
  std::vector<Eigen::Vector3d> source, target;
  for (int k = 0; k < 400; ++k) {
    const Eigen::Vector3d p(room(rng), room(rng), 0);
    source.push_back(p);
    Eigen::Vector3d q = R * p + t;
    q.x() += noise(rng);
    q.y() += noise(rng);
    target.push_back(q);
  }
  auto r = RegisterPoints3d(source, target, options);
  ASSERT_TRUE(r.ok() && r->accepted) << (r.ok() ? r->reason : r.status().ToString());
  EXPECT_NEAR(r->planar.theta, 0.4, 0.005);
  const double expected = 0.05 * 0.05 / 400;
  EXPECT_NEAR(r->covariance[0], expected, 0.15 * expected);
  EXPECT_NEAR(r->covariance[4], expected, 0.15 * expected);
}

TEST(RigidRegistrationTest, CollinearPointsAreRejectedNotFitted) {
  std::vector<Eigen::Vector3d> line, moved;
  for (int k = 0; k < 20; ++k) {
    line.emplace_back(0.3 * k, 0, 1);
    moved.emplace_back(0.3 * k + 1, 0, 1);
  }
  auto r = RegisterPoints3d(line, moved);
  ASSERT_TRUE(r.ok()) << r.status();
  EXPECT_FALSE(r->accepted);
  EXPECT_NE(r->reason.find("non-degenerate"), std::string::npos) << r->reason;
}

TEST(RigidRegistrationTest, BadInputNamesWhatIsWrong) {
  const Scene s = MakeScene(10, 0, 0, Yaw(0), {0, 0, 0}, 1);
  std::vector<Eigen::Vector3d> shorter(s.target.begin(), s.target.end() - 1);
  auto mismatch = RegisterPoints3d(s.source, shorter);
  ASSERT_FALSE(mismatch.ok());
  EXPECT_NE(mismatch.status().message().find("correspond"), std::string::npos);
  std::vector<Eigen::Vector3d> nan = s.target;
  nan[4].x() = std::nan("");
  auto not_finite = RegisterPoints3d(s.source, nan);
  ASSERT_FALSE(not_finite.ok());
  EXPECT_NE(not_finite.status().message().find("point 4"), std::string::npos);
  RigidRegistrationOptions options;
  options.inlier_threshold_m = 0;
  auto bad_options = RegisterPoints3d(s.source, s.target, options);
  ASSERT_FALSE(bad_options.ok());
  EXPECT_NE(bad_options.status().message().find("inlier_threshold_m"), std::string::npos);
  auto too_few = RegisterPoints3d({s.source[0], s.source[1]}, {s.target[0], s.target[1]});
  ASSERT_TRUE(too_few.ok());
  EXPECT_FALSE(too_few->accepted);
}

}  // namespace
}  // namespace loopmap
