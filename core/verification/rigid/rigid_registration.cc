#include "core/verification/rigid/rigid_registration.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "Eigen/Geometry"
#include "Eigen/LU"
#include "absl/strings/str_format.h"

namespace loopmap {
namespace {

struct Fit {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
};

// Umeyama's closed form without scaling (Eigen's implementation of it).
Fit FitRigid(const std::vector<Eigen::Vector3d>& source, const std::vector<Eigen::Vector3d>& target,
             const std::vector<int>& indices) {
  Eigen::Matrix3Xd src(3, indices.size()), dst(3, indices.size());
  for (size_t k = 0; k < indices.size(); ++k) {
    src.col(static_cast<Eigen::Index>(k)) = source[static_cast<size_t>(indices[k])];
    dst.col(static_cast<Eigen::Index>(k)) = target[static_cast<size_t>(indices[k])];
  }
  const Eigen::Matrix4d T = Eigen::umeyama(src, dst, /*with_scaling=*/false);
  return {T.topLeftCorner<3, 3>(), T.topRightCorner<3, 1>()};
}

std::vector<int> Inliers(const std::vector<Eigen::Vector3d>& source,
                         const std::vector<Eigen::Vector3d>& target, const Fit& fit,
                         double threshold) {
  std::vector<int> inliers;
  const double t2 = threshold * threshold;
  for (size_t k = 0; k < source.size(); ++k) {
    if ((target[k] - (fit.R * source[k] + fit.t)).squaredNorm() < t2) {
      inliers.push_back(static_cast<int>(k));
    }
  }
  return inliers;
}

double TriangleArea(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  return 0.5 * (b - a).cross(c - a).norm();
}

}  // namespace

absl::Status RigidRegistrationOptions::Validate() const {
  const auto bad = [](const char* field, double value) {
    return absl::InvalidArgumentError(
        absl::StrFormat("RigidRegistrationOptions.%s is out of range: %g", field, value));
  };
  if (!(inlier_threshold_m > 0)) return bad("inlier_threshold_m", inlier_threshold_m);
  if (!(confidence > 0 && confidence < 1)) return bad("confidence", confidence);
  if (max_iterations < 1) return bad("max_iterations", max_iterations);
  if (min_inliers < 3) return bad("min_inliers", min_inliers);
  if (!(min_sample_area_m2 >= 0)) return bad("min_sample_area_m2", min_sample_area_m2);
  if (!(min_sigma_m >= 0)) return bad("min_sigma_m", min_sigma_m);
  if (!(min_sigma_rad >= 0)) return bad("min_sigma_rad", min_sigma_rad);
  return absl::OkStatus();
}

absl::StatusOr<RigidRegistration> RegisterPoints3d(const std::vector<Eigen::Vector3d>& source,
                                                   const std::vector<Eigen::Vector3d>& target,
                                                   const RigidRegistrationOptions& options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  if (source.size() != target.size()) {
    return absl::InvalidArgumentError(
        absl::StrFormat("source has %d points but target %d: they must correspond one to one",
                        static_cast<int>(source.size()), static_cast<int>(target.size())));
  }
  for (size_t k = 0; k < source.size(); ++k) {
    if (!source[k].allFinite() || !target[k].allFinite()) {
      return absl::InvalidArgumentError(absl::StrFormat("point %d is not finite", k));
    }
  }
  RigidRegistration result;
  const int n = static_cast<int>(source.size());
  if (n < std::max(3, options.min_inliers)) {
    result.reason = absl::StrFormat("rejected: %d correspondences < %d needed", n,
                                    std::max(3, options.min_inliers));
    return result;
  }
  std::mt19937 rng(options.seed);
  std::uniform_int_distribution<int> pick(0, n - 1);
  std::vector<int> best;
  int needed = options.max_iterations;
  for (int it = 0; it < needed && it < options.max_iterations; ++it) {
    ++result.iterations;
    const int a = pick(rng), b = pick(rng), c = pick(rng);
    if (a == b || b == c || a == c) continue;
    const size_t ua = static_cast<size_t>(a), ub = static_cast<size_t>(b),
                 uc = static_cast<size_t>(c);
    // Degenerate in either set: no rotation to be had from it.
    if (TriangleArea(source[ua], source[ub], source[uc]) < options.min_sample_area_m2 ||
        TriangleArea(target[ua], target[ub], target[uc]) < options.min_sample_area_m2) {
      continue;
    }
    std::vector<int> inliers =
        Inliers(source, target, FitRigid(source, target, {a, b, c}), options.inlier_threshold_m);
    if (inliers.size() <= best.size()) continue;
    best = std::move(inliers);
    // N = log(1 - p) / log(1 - w^3), adapted as the consensus grows.
    const double w = static_cast<double>(best.size()) / n;
    const double miss = 1.0 - w * w * w;
    if (miss <= 0) {
      needed = 0;
    } else {
      needed = static_cast<int>(std::min<double>(
          options.max_iterations, std::ceil(std::log(1.0 - options.confidence) / std::log(miss))));
    }
  }
  if (best.size() < 3) {
    result.reason = "rejected: no non-degenerate sample of 3 correspondences";
    return result;
  }
  // Refit on the consensus, then once more on the refit's own inliers.
  Fit fit = FitRigid(source, target, best);
  std::vector<int> inliers = Inliers(source, target, fit, options.inlier_threshold_m);
  if (inliers.size() >= 3) fit = FitRigid(source, target, inliers);
  result.R = fit.R;
  result.t = fit.t;
  result.inlier_indices = inliers;
  result.inliers = static_cast<int>(inliers.size());
  result.planar = {fit.t.x(), fit.t.y(), std::atan2(fit.R(1, 0), fit.R(0, 0))};

  // Planar Gauss-Newton covariance over (x, y, yaw): residual r = y - (p' +
  // t) with p' = R p; dr/dx = (-1, 0), dr/dy = (0, -1), dr/dyaw = (p'_y,
  // -p'_x).
  Eigen::Matrix3d JtJ = Eigen::Matrix3d::Zero();
  double sum_sq = 0;
  for (int k : inliers) {
    const Eigen::Vector3d p = fit.R * source[static_cast<size_t>(k)];
    const Eigen::Vector3d r = target[static_cast<size_t>(k)] - (p + fit.t);
    sum_sq += r.squaredNorm();
    Eigen::Matrix<double, 2, 3> J;
    J << -1, 0, p.y(), 0, -1, -p.x();
    JtJ += J.transpose() * J;
  }
  result.rmse_m = std::sqrt(sum_sq / std::max<size_t>(1, inliers.size()));
  // Planar points (every z zero, as panorama_registration.h makes them) have
  // two residual components each and three parameters, not three and six:
  // counting 3n - 6 would put the noise at 2/3 of its size.
  const bool planar = std::all_of(inliers.begin(), inliers.end(), [&](int k) {
    return source[static_cast<size_t>(k)].z() == 0 && target[static_cast<size_t>(k)].z() == 0;
  });
  const double n_inliers = static_cast<double>(inliers.size());
  const double dof = std::max(1.0, planar ? 2.0 * n_inliers - 3.0 : 3.0 * n_inliers - 6.0);
  const double sigma2 = sum_sq / dof;
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();
  Eigen::FullPivLU<Eigen::Matrix3d> lu(JtJ);
  if (lu.isInvertible()) covariance = sigma2 * lu.inverse();
  const double floors[3] = {options.min_sigma_m * options.min_sigma_m,
                            options.min_sigma_m * options.min_sigma_m,
                            options.min_sigma_rad * options.min_sigma_rad};
  for (int i = 0; i < 3; ++i) covariance(i, i) = std::max(covariance(i, i), floors[i]);
  for (int i = 0; i < 9; ++i) result.covariance[static_cast<size_t>(i)] = covariance(i / 3, i % 3);

  result.accepted = result.inliers >= options.min_inliers;
  result.reason =
      absl::StrFormat("%s: %d inliers of %d, rmse %.3f m",
                      result.accepted ? "accepted" : "rejected", result.inliers, n, result.rmse_m);
  if (!result.accepted) absl::StrAppendFormat(&result.reason, " (< %d)", options.min_inliers);
  return result;
}

}  // namespace loopmap
