#include "core/verification/laser/icp2d.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "Eigen/Dense"
#include "absl/container/flat_hash_map.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace loopmap {
namespace {

// Uniform grid over the reference points for nearest-point queries within a
// radius no larger than the cell size (3 x 3 cells cover it).
class ReferenceGrid {
 public:
  ReferenceGrid(const std::vector<Eigen::Vector2d>& points, double cell)
      : points_(points), cell_(cell) {
    for (int i = 0; i < static_cast<int>(points.size()); ++i) cells_[Key(points[i])].push_back(i);
  }

  // Index of the nearest point within `radius` (<= cell size) of q, or -1.
  int Nearest(const Eigen::Vector2d& q, double radius) const {
    const int64_t cx = Coord(q.x()), cy = Coord(q.y());
    int best = -1;
    double best_d2 = radius * radius;
    for (int64_t dx = -1; dx <= 1; ++dx) {
      for (int64_t dy = -1; dy <= 1; ++dy) {
        auto it = cells_.find(Pack(cx + dx, cy + dy));
        if (it == cells_.end()) continue;
        for (int i : it->second) {
          const double d2 = (points_[i] - q).squaredNorm();
          if (d2 < best_d2 || (d2 == best_d2 && best >= 0 && i < best)) {
            best_d2 = d2;
            best = i;
          }
        }
      }
    }
    return best;
  }

 private:
  int64_t Coord(double v) const { return static_cast<int64_t>(std::floor(v / cell_)); }
  static int64_t Pack(int64_t x, int64_t y) { return (x << 32) ^ (y & 0xffffffff); }
  int64_t Key(const Eigen::Vector2d& p) const { return Pack(Coord(p.x()), Coord(p.y())); }

  const std::vector<Eigen::Vector2d>& points_;
  double cell_;
  absl::flat_hash_map<int64_t, std::vector<int>> cells_;
};

struct Correspondence {
  int sensor = 0;
  int j1 = 0;
  Eigen::Vector2d normal;
  double error = 0.0;  // n^T (q - p_j1)
};

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

bool IsSegment(const LaserPoints& ref, int a, int b, double max_len) {
  if (a < 0 || b < 0 || a >= static_cast<int>(ref.points.size()) ||
      b >= static_cast<int>(ref.points.size())) {
    return false;
  }
  return std::abs(ref.beam[a] - ref.beam[b]) == 1 &&
         (ref.points[a] - ref.points[b]).norm() <= max_len;
}

Eigen::Vector2d Apply(const Pose2& T, const Eigen::Vector2d& p) {
  const double c = std::cos(T.theta), s = std::sin(T.theta);
  return {c * p.x() - s * p.y() + T.x, s * p.x() + c * p.y() + T.y};
}

// Per reference point, the unit normal of the line fitted (principal axis)
// to it and its chain of segment neighbours within normal_radius_m; NaN if
// fewer than three points qualify. Close to the scanner adjacent returns are
// centimetres apart, so a two-point segment normal is dominated by range
// noise; the fit is what keeps a corridor's walls from constraining motion
// along the corridor.
std::vector<Eigen::Vector2d> FitNormals(const LaserPoints& ref, const Icp2dOptions& o) {
  const int n = static_cast<int>(ref.points.size());
  std::vector<Eigen::Vector2d> normals(n, Eigen::Vector2d::Constant(NAN));
  for (int j = 0; j < n; ++j) {
    int lo = j, hi = j;
    while (IsSegment(ref, lo - 1, lo, o.max_segment_length_m) &&
           (ref.points[lo - 1] - ref.points[j]).norm() <= o.normal_radius_m) {
      --lo;
    }
    while (IsSegment(ref, hi, hi + 1, o.max_segment_length_m) &&
           (ref.points[hi + 1] - ref.points[j]).norm() <= o.normal_radius_m) {
      ++hi;
    }
    if (hi - lo + 1 < 3) continue;
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (int k = lo; k <= hi; ++k) mean += ref.points[k];
    mean /= hi - lo + 1;
    Eigen::Matrix2d C = Eigen::Matrix2d::Zero();
    for (int k = lo; k <= hi; ++k) {
      const Eigen::Vector2d d = ref.points[k] - mean;
      C += d * d.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(C);
    normals[j] = eig.eigenvectors().col(0);  // Smallest spread: the normal.
  }
  return normals;
}

std::vector<Correspondence> FindCorrespondences(const LaserPoints& ref, const ReferenceGrid& grid,
                                                const std::vector<Eigen::Vector2d>& normals,
                                                const LaserPoints& sensor, const Pose2& T,
                                                double radius, const Icp2dOptions& o) {
  std::vector<Correspondence> out;
  out.reserve(sensor.points.size());
  for (int i = 0; i < static_cast<int>(sensor.points.size()); ++i) {
    const Eigen::Vector2d q = Apply(T, sensor.points[i]);
    const int j1 = grid.Nearest(q, radius);
    if (j1 < 0) continue;
    int j2 = -1;
    double best = std::numeric_limits<double>::infinity();
    for (int cand : {j1 - 1, j1 + 1}) {
      if (!IsSegment(ref, j1, cand, o.max_segment_length_m)) continue;
      const double d = (ref.points[cand] - q).squaredNorm();
      if (d < best) {
        best = d;
        j2 = cand;
      }
    }
    if (j2 < 0) continue;
    Eigen::Vector2d n = normals[j1];
    if (!n.allFinite()) {
      const Eigen::Vector2d dir = (ref.points[j2] - ref.points[j1]).normalized();
      n = Eigen::Vector2d(-dir.y(), dir.x());
    }
    out.push_back({i, j1, n, n.dot(q - ref.points[j1])});
  }
  return out;
}

std::vector<Correspondence> Trim(std::vector<Correspondence> c, const Icp2dOptions& o) {
  if (c.empty()) return c;
  std::vector<double> abs_e;
  abs_e.reserve(c.size());
  for (const Correspondence& k : c) abs_e.push_back(std::abs(k.error));
  const double limit1 = Quantile(abs_e, o.outliers_max_perc);
  const double limit2 = o.outliers_adaptive_mult * Quantile(abs_e, o.outliers_adaptive_order);
  const double limit = std::max(o.residual_floor_m, std::min(limit1, limit2));
  std::vector<Correspondence> kept;
  kept.reserve(c.size());
  for (const Correspondence& k : c) {
    if (std::abs(k.error) <= limit) kept.push_back(k);
  }
  if (!o.remove_doubles) return kept;
  absl::flat_hash_map<int, double> nearest;
  for (const Correspondence& k : kept) {
    auto [it, inserted] = nearest.try_emplace(k.j1, std::abs(k.error));
    if (!inserted) it->second = std::min(it->second, std::abs(k.error));
  }
  std::vector<Correspondence> out;
  out.reserve(kept.size());
  for (const Correspondence& k : kept) {
    if (std::abs(k.error) <= 3.0 * nearest[k.j1] + o.residual_floor_m) out.push_back(k);
  }
  return out;
}

// Rows of J for the current estimate: de/d(t_x, t_y, theta).
Eigen::Matrix<double, 1, 3> JacobianRow(const Correspondence& k, const LaserPoints& sensor,
                                        double theta) {
  const Eigen::Vector2d& p = sensor.points[k.sensor];
  const double c = std::cos(theta), s = std::sin(theta);
  const Eigen::Vector2d dq(-s * p.x() - c * p.y(), c * p.x() - s * p.y());
  return {k.normal.x(), k.normal.y(), k.normal.dot(dq)};
}

}  // namespace

LaserPoints ScanToPoints(double angle_min, double angle_increment, absl::Span<const float> ranges,
                         double max_range_m) {
  LaserPoints out;
  for (size_t i = 0; i < ranges.size(); ++i) {
    const double r = ranges[i];
    if (!std::isfinite(r) || r <= 0.0 || r >= max_range_m) continue;
    const double a = angle_min + static_cast<double>(i) * angle_increment;
    out.points.emplace_back(r * std::cos(a), r * std::sin(a));
    out.beam.push_back(static_cast<int32_t>(i));
  }
  return out;
}

absl::Status Icp2dOptions::Validate() const {
  auto pos = [](double v) { return std::isfinite(v) && v > 0.0; };
  auto unit = [](double v) { return v > 0.0 && v <= 1.0; };
  if (max_iterations < 1 || !pos(initial_correspondence_dist_m) ||
      !pos(final_correspondence_dist_m) ||
      final_correspondence_dist_m > initial_correspondence_dist_m || !pos(epsilon_xy_m) ||
      !pos(epsilon_theta_rad) || !pos(epsilon_residual_m) || !unit(outliers_max_perc) ||
      !unit(outliers_adaptive_order) || !pos(outliers_adaptive_mult) ||
      !pos(max_segment_length_m) || !pos(normal_radius_m) || !pos(residual_floor_m) ||
      !pos(inlier_distance_m) || !pos(max_linear_correction_m) ||
      !pos(max_angular_correction_rad) || !pos(covariance_inflation) || !pos(max_variance) ||
      !pos(min_sigma_xy_m) || !pos(min_sigma_theta_rad) || min_correspondences < 3 ||
      !(min_overlap >= 0.0 && min_overlap <= 1.0) ||
      !(min_information_condition >= 0.0 && min_information_condition <= 1.0) ||
      !pos(max_mean_residual_m)) {
    return absl::InvalidArgumentError(
        "invalid Icp2dOptions: distances, epsilons, sigmas and the inflation must be finite "
        "and > 0, final <= initial correspondence distance, quantiles in (0, 1], "
        "min_correspondences >= 3, min_overlap in [0, 1]");
  }
  return absl::OkStatus();
}

Icp2dResult RegisterScans(const LaserPoints& reference, const LaserPoints& sensor,
                          const Pose2& T_reference_sensor_guess, const Icp2dOptions& o) {
  Icp2dResult result;
  result.T_reference_sensor = T_reference_sensor_guess;
  result.sensor_points = static_cast<int>(sensor.points.size());
  if (absl::Status s = o.Validate(); !s.ok()) {
    result.reason = absl::StrCat("rejected: ", s.message());
    return result;
  }
  if (reference.points.size() < 3 || sensor.points.size() < 3) {
    result.reason = absl::StrCat("rejected: too few returns (reference ", reference.points.size(),
                                 ", sensor ", sensor.points.size(), ")");
    return result;
  }
  // One grid per correspondence level, its cell the level's radius: a 3 x 3
  // neighbourhood then holds few points at the fine levels, where most
  // iterations run (one 1.5 m grid for every level cost ~4x more).
  std::vector<std::pair<double, ReferenceGrid>> grids;
  auto grid_for = [&](double radius) -> const ReferenceGrid& {
    for (const auto& [r, g] : grids) {
      if (r == radius) return g;
    }
    grids.emplace_back(radius, ReferenceGrid(reference.points, radius));
    return grids.back().second;
  };
  grids.reserve(8);
  const std::vector<Eigen::Vector2d> normals = FitNormals(reference, o);
  Pose2 T = T_reference_sensor_guess;
  double radius = o.initial_correspondence_dist_m;
  std::vector<Correspondence> corr;
  std::string failure;
  for (result.iterations = 1; result.iterations <= o.max_iterations; ++result.iterations) {
    corr = Trim(FindCorrespondences(reference, grid_for(radius), normals, sensor, T, radius, o), o);
    if (static_cast<int>(corr.size()) < 3) {
      failure = absl::StrCat("only ", corr.size(), " correspondences");
      break;
    }
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    Eigen::Vector3d g = Eigen::Vector3d::Zero();
    for (const Correspondence& k : corr) {
      const Eigen::Matrix<double, 1, 3> J = JacobianRow(k, sensor, T.theta);
      H += J.transpose() * J;
      g += J.transpose() * k.error;
    }
    // A tiny ridge keeps a corridor's singular direction from exploding the
    // step; the data still decide every well-constrained direction.
    H.diagonal().array() += 1e-9 * std::max(1.0, H.trace());
    const Eigen::Vector3d delta = -H.ldlt().solve(g);
    if (!delta.allFinite()) {
      failure = "singular normal equations";
      break;
    }
    T = {T.x + delta.x(), T.y + delta.y(), WrapAngle(T.theta + delta.z())};
    const Pose2 correction = Between(T_reference_sensor_guess, T);
    if (std::hypot(correction.x, correction.y) > o.max_linear_correction_m ||
        std::abs(correction.theta) > o.max_angular_correction_rad) {
      failure = absl::StrFormat("correction %.2f m / %.2f rad from the guess exceeds the limit",
                                std::hypot(correction.x, correction.y), correction.theta);
      break;
    }
    // Converged when the step is tiny, or when it moves the residuals by less
    // than epsilon_residual_m RMS: in a corridor the unconstrained direction keeps
    // taking noise-driven steps that change nothing the data can see.
    const double residual_change_rms =
        std::sqrt(std::max(0.0, delta.dot(H * delta)) / static_cast<double>(corr.size()));
    if ((std::hypot(delta.x(), delta.y()) < o.epsilon_xy_m &&
         std::abs(delta.z()) < o.epsilon_theta_rad) ||
        residual_change_rms < o.epsilon_residual_m) {
      if (radius <= o.final_correspondence_dist_m) {
        result.converged = true;
        break;
      }
      radius = std::max(o.final_correspondence_dist_m, radius / 2);
    }
  }
  result.iterations = std::min(result.iterations, o.max_iterations);
  result.T_reference_sensor = T;
  if (!result.converged && failure.empty()) {
    failure = absl::StrCat("no convergence in ", o.max_iterations, " iterations");
  }

  // Final statistics at the estimate, at the final correspondence distance.
  corr = Trim(FindCorrespondences(reference, grid_for(o.final_correspondence_dist_m), normals,
                                  sensor, T, o.final_correspondence_dist_m, o),
              o);
  result.correspondences = static_cast<int>(corr.size());
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  double sum_abs = 0.0, sum_sq = 0.0;
  int inliers = 0;
  for (const Correspondence& k : corr) {
    const Eigen::Matrix<double, 1, 3> J = JacobianRow(k, sensor, T.theta);
    H += J.transpose() * J;
    sum_abs += std::abs(k.error);
    sum_sq += k.error * k.error;
    if (std::abs(k.error) < o.inlier_distance_m) ++inliers;
  }
  result.overlap_ratio = static_cast<double>(inliers) / result.sensor_points;
  if (!corr.empty()) result.mean_residual_m = sum_abs / corr.size();
  if (corr.size() > 3) {
    const double sigma2 = std::max(o.residual_floor_m * o.residual_floor_m,
                                   sum_sq / static_cast<double>(corr.size() - 3));
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> xy(H.topLeftCorner<2, 2>());
    const double hi = xy.eigenvalues()(1);
    result.information_condition = hi > 0.0 ? std::max(0.0, xy.eigenvalues()(0)) / hi : 0.0;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(H);
    Eigen::Vector3d variances;
    for (int i = 0; i < 3; ++i) {
      const double info = eig.eigenvalues()(i);
      variances(i) = info > 0.0 ? std::min(o.max_variance, o.covariance_inflation * sigma2 / info)
                                : o.max_variance;
    }
    result.covariance =
        eig.eigenvectors() * variances.asDiagonal() * eig.eigenvectors().transpose();
    result.covariance.diagonal() +=
        Eigen::Vector3d(o.min_sigma_xy_m * o.min_sigma_xy_m, o.min_sigma_xy_m * o.min_sigma_xy_m,
                        o.min_sigma_theta_rad * o.min_sigma_theta_rad);
  }

  const std::string stats = absl::StrFormat(
      "overlap %.2f, %d correspondences, mean residual %.3f m, %d iterations", result.overlap_ratio,
      result.correspondences, result.mean_residual_m, result.iterations);
  if (!result.converged) {
    result.reason = absl::StrCat("rejected: ", failure, " (", stats, ")");
  } else if (result.correspondences < o.min_correspondences) {
    result.reason = absl::StrCat("rejected: ", result.correspondences, " correspondences < ",
                                 o.min_correspondences, " (", stats, ")");
  } else if (result.overlap_ratio < o.min_overlap) {
    result.reason = absl::StrFormat("rejected: overlap %.2f < %.2f (%s)", result.overlap_ratio,
                                    o.min_overlap, stats);
  } else if (result.mean_residual_m > o.max_mean_residual_m) {
    result.reason = absl::StrFormat("rejected: mean residual %.3f m > %.3f m (%s)",
                                    result.mean_residual_m, o.max_mean_residual_m, stats);
  } else if (result.information_condition < o.min_information_condition) {
    result.reason =
        absl::StrFormat("rejected: degenerate geometry, condition %.3f < %.3f (%s)",
                        result.information_condition, o.min_information_condition, stats);
  } else {
    result.accepted = true;
    result.reason = absl::StrCat("accepted: ", stats);
  }
  return result;
}

ScanAgreement AgreementAlongBeams(const LaserPoints& viewer, const LaserPoints& seen,
                                  const Pose2& T_viewer_seen, double tolerance_m) {
  ScanAgreement out;
  const size_t n = viewer.points.size();
  if (n < 2 || seen.points.empty()) return out;
  // The viewer's returns by bearing (beam order is bearing order for a
  // scanner sweeping one way; sorting makes no assumption about the sign).
  std::vector<std::pair<double, double>> rays(n);  // (bearing, range)
  for (size_t i = 0; i < n; ++i) {
    rays[i] = {std::atan2(viewer.points[i].y(), viewer.points[i].x()), viewer.points[i].norm()};
  }
  std::sort(rays.begin(), rays.end());
  // Spacing of the viewer's returns: the bearing step per beam index times
  // the smallest index gap (a decimated scan keeps every k-th beam).
  double per_beam = std::numeric_limits<double>::infinity();
  int min_gap = std::numeric_limits<int>::max();
  for (size_t i = 1; i < n; ++i) {
    const int gap = viewer.beam[i] - viewer.beam[i - 1];
    const Eigen::Vector2d& a = viewer.points[i - 1];
    const Eigen::Vector2d& b = viewer.points[i];
    const double step = std::abs(WrapAngle(std::atan2(b.y(), b.x()) - std::atan2(a.y(), a.x())));
    if (gap < 1 || step < 1e-6) continue;
    per_beam = std::min(per_beam, step / gap);
    min_gap = std::min(min_gap, gap);
  }
  const double spacing = per_beam * min_gap;
  if (!std::isfinite(spacing)) return out;
  const double window = 1.5 * spacing;
  for (const Eigen::Vector2d& p : seen.points) {
    const Eigen::Vector2d q = Apply(T_viewer_seen, p);
    const double bearing = std::atan2(q.y(), q.x());
    const double range = q.norm();
    auto it = std::lower_bound(rays.begin(), rays.end(), std::make_pair(bearing, -1.0));
    // Nearest ray by bearing (no wrap: a 360-degree scan's seam loses a beam).
    size_t k = it == rays.end() ? n - 1 : static_cast<size_t>(it - rays.begin());
    if (k > 0 && std::abs(rays[k - 1].first - bearing) < std::abs(rays[k].first - bearing)) --k;
    if (std::abs(rays[k].first - bearing) > window) continue;
    ++out.visible;
    bool agree = false, beyond = true;
    for (size_t j = k == 0 ? 0 : k - 1; j <= std::min(n - 1, k + 1); ++j) {
      if (std::abs(rays[j].first - bearing) > 2.5 * spacing) continue;
      const double r = rays[j].second;
      agree = agree || std::abs(r - range) <= tolerance_m;
      beyond = beyond && r > range + tolerance_m;
    }
    out.agree += agree;
    out.violate += !agree && beyond;
  }
  return out;
}

LaserPoints DecimatePoints(const LaserPoints& in, int max_points) {
  if (max_points <= 0 || static_cast<int>(in.points.size()) <= max_points) return in;
  const size_t step = (in.points.size() + max_points - 1) / max_points;
  LaserPoints out;
  for (size_t i = 0; i < in.points.size(); i += step) {
    out.points.push_back(in.points[i]);
    out.beam.push_back(in.beam[i]);
  }
  return out;
}

}  // namespace loopmap
