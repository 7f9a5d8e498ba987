#include "core/graph/optimizer/se3_optimizer.h"

#include <array>
#include <chrono>

#include "Eigen/Cholesky"
#include "absl/strings/str_format.h"
#include "ceres/ceres.h"

namespace loopmap {
namespace {

// g2o's EDGE_SE3:QUAT error, whitened: r = U [t_D; vec(q_D)], q_D with w >= 0.
struct Se3EdgeResidual {
  explicit Se3EdgeResidual(const Se3Edge& edge)
      : t_z(edge.T_from_to.t),
        q_z(edge.T_from_to.q.normalized()),
        sqrt_information(edge.information.llt().matrixL().transpose()) {}

  template <typename T>
  bool operator()(const T* t_i_ptr, const T* q_i_ptr, const T* t_j_ptr, const T* q_j_ptr,
                  T* residuals) const {
    Eigen::Map<const Eigen::Matrix<T, 3, 1>> t_i(t_i_ptr), t_j(t_j_ptr);
    Eigen::Map<const Eigen::Quaternion<T>> q_i(q_i_ptr), q_j(q_j_ptr);
    const Eigen::Quaternion<T> q_i_inv = q_i.conjugate();
    const Eigen::Quaternion<T> q_z_inv = q_z.conjugate().template cast<T>();
    const Eigen::Matrix<T, 3, 1> t_ij = q_i_inv * (t_j - t_i);
    const Eigen::Matrix<T, 3, 1> t_d = q_z_inv * (t_ij - t_z.template cast<T>());
    Eigen::Quaternion<T> q_d = q_z_inv * (q_i_inv * q_j);
    if (q_d.w() < T(0)) q_d.coeffs() = -q_d.coeffs();
    Eigen::Matrix<T, 6, 1> e;
    e << t_d, q_d.vec();
    Eigen::Map<Eigen::Matrix<T, 6, 1>> r(residuals);
    r = sqrt_information.template cast<T>() * e;
    return true;
  }

  Eigen::Vector3d t_z;
  Eigen::Quaterniond q_z;
  Eigen::Matrix<double, 6, 6> sqrt_information;
};

}  // namespace

absl::Status Se3OptimizerOptions::Validate() const {
  if (!(initial_trust_region_radius > 0.0)) {
    return absl::InvalidArgumentError(
        "Se3OptimizerOptions.initial_trust_region_radius must be > 0");
  }
  if (max_iterations < 0) {
    return absl::InvalidArgumentError("Se3OptimizerOptions.max_iterations must be >= 0");
  }
  if (!(function_tolerance >= 0.0)) {
    return absl::InvalidArgumentError("Se3OptimizerOptions.function_tolerance must be >= 0");
  }
  if (num_threads < 1) {
    return absl::InvalidArgumentError("Se3OptimizerOptions.num_threads must be >= 1");
  }
  return absl::OkStatus();
}

absl::StatusOr<Se3OptimizerResult> OptimizeSe3(const Se3Problem& problem,
                                               const Se3OptimizerOptions& options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  if (absl::Status s = problem.Validate(); !s.ok()) return s;
  const std::vector<Pose3> initial = options.initialize_from_problem
                                         ? problem.poses
                                         : InitialSe3Poses(problem, /*odometry_first=*/false);
  std::vector<std::array<double, 3>> t(initial.size());
  std::vector<std::array<double, 4>> q(initial.size());
  for (size_t k = 0; k < initial.size(); ++k) {
    Eigen::Map<Eigen::Vector3d>(t[k].data()) = initial[k].t;
    Eigen::Map<Eigen::Quaterniond>(q[k].data()) = initial[k].q.normalized();
  }
  ceres::Problem ceres_problem;
  ceres::Manifold* quaternion_manifold = new ceres::EigenQuaternionManifold;
  for (size_t k = 0; k < initial.size(); ++k) {
    ceres_problem.AddParameterBlock(t[k].data(), 3);
    ceres_problem.AddParameterBlock(q[k].data(), 4, quaternion_manifold);
  }
  for (const Se3Edge& edge : problem.edges) {
    const int i = static_cast<int>(edge.from.value()), j = static_cast<int>(edge.to.value());
    ceres_problem.AddResidualBlock(
        new ceres::AutoDiffCostFunction<Se3EdgeResidual, 6, 3, 4, 3, 4>(new Se3EdgeResidual(edge)),
        nullptr, t[i].data(), q[i].data(), t[j].data(), q[j].data());
  }
  std::vector<NodeId> fixed = problem.fixed;
  if (fixed.empty() && !initial.empty()) fixed.push_back(NodeId(0));
  for (NodeId id : fixed) {
    ceres_problem.SetParameterBlockConstant(t[id.value()].data());
    ceres_problem.SetParameterBlockConstant(q[id.value()].data());
  }
  ceres::Solver::Options o;
  o.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  o.initial_trust_region_radius = options.initial_trust_region_radius;
  o.max_trust_region_radius = std::max(1e16, options.initial_trust_region_radius);
  o.max_num_iterations = options.max_iterations;
  o.function_tolerance = options.function_tolerance;
  o.num_threads = options.num_threads;
  o.logging_type = ceres::SILENT;
  ceres::Solver::Summary ceres_summary;
  const auto start = std::chrono::steady_clock::now();
  ceres::Solve(o, &ceres_problem, &ceres_summary);

  Se3OptimizerResult result;
  result.summary.solve_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  result.poses.resize(initial.size());
  for (size_t k = 0; k < initial.size(); ++k) {
    result.poses[k] = {Eigen::Map<const Eigen::Vector3d>(t[k].data()),
                       Eigen::Map<const Eigen::Quaterniond>(q[k].data()).normalized()};
  }
  result.summary.initial_chi2 = Se3Chi2(problem, initial);
  result.summary.final_chi2 = Se3Chi2(problem, result.poses);
  result.summary.iterations = static_cast<int>(ceres_summary.iterations.size()) - 1;
  result.summary.message = ceres_summary.message;
  result.summary.converged = ceres_summary.termination_type == ceres::CONVERGENCE;
  result.summary.termination = ceres::TerminationTypeToString(ceres_summary.termination_type);
  return result;
}

}  // namespace loopmap
