#include "core/graph/optimizer/se2_optimizer.h"

#include <chrono>
#include <cmath>

#include "absl/strings/str_format.h"
#include "ceres/ceres.h"
#include "core/graph/optimizer/se2_edge_cost.h"
#include "core/graph/optimizer/se2_gauss_newton.h"

namespace loopmap {

absl::Status Se2OptimizerOptions::Validate() const {
  if (backend != Backend::kGaussNewton && backend != Backend::kCeres) {
    return absl::InvalidArgumentError(
        absl::StrFormat("Se2OptimizerOptions.backend must be kGaussNewton or kCeres, got %d",
                        static_cast<int>(backend)));
  }
  if (method != Method::kLevenbergMarquardt && method != Method::kDogleg) {
    return absl::InvalidArgumentError("Se2OptimizerOptions.method is not a known method");
  }
  if (sparse_library != SparseLibrary::kSuiteSparse &&
      sparse_library != SparseLibrary::kEigenSparse) {
    return absl::InvalidArgumentError("Se2OptimizerOptions.sparse_library is not known");
  }
  if (!(initial_trust_region_radius > 0.0) || !std::isfinite(initial_trust_region_radius)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("Se2OptimizerOptions.initial_trust_region_radius must be finite and > 0, "
                        "got %g",
                        initial_trust_region_radius));
  }
  if (max_iterations < 0) {
    return absl::InvalidArgumentError(
        absl::StrFormat("Se2OptimizerOptions.max_iterations must be >= 0, got %d", max_iterations));
  }
  if (!(function_tolerance >= 0.0) || !(gradient_tolerance >= 0.0) ||
      !(parameter_tolerance >= 0.0)) {
    return absl::InvalidArgumentError("Se2OptimizerOptions tolerances must be >= 0");
  }
  if (num_threads < 1) {
    return absl::InvalidArgumentError(
        absl::StrFormat("Se2OptimizerOptions.num_threads must be >= 1, got %d", num_threads));
  }
  return absl::OkStatus();
}

absl::StatusOr<std::unique_ptr<Se2Optimizer>> Se2Optimizer::Create(
    const Se2Problem& problem, const Se2OptimizerOptions& options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  if (absl::Status s = problem.Validate(); !s.ok()) return s;
  return std::unique_ptr<Se2Optimizer>(new Se2Optimizer(problem, options));
}

Se2Optimizer::Se2Optimizer(const Se2Problem& problem, const Se2OptimizerOptions& options)
    : problem_(problem), options_(options) {
  const std::vector<Pose2> initial = InitialSe2Poses(problem_, options_.initialization);
  parameters_.resize(initial.size());
  for (size_t k = 0; k < initial.size(); ++k) {
    parameters_[k] = {initial[k].x, initial[k].y, initial[k].theta};
  }
  ceres::Problem::Options problem_options;
  problem_options.enable_fast_removal = false;
  ceres_problem_ = std::make_unique<ceres::Problem>(problem_options);
  for (auto& block : parameters_) ceres_problem_->AddParameterBlock(block.data(), 3);
  for (const Se2Edge& edge : problem_.edges) {
    ceres::CostFunction* cost =
        options_.analytic_jacobian
            ? static_cast<ceres::CostFunction*>(new Se2EdgeAnalyticCost(edge))
            : Se2EdgeResidual::Create(edge);
    ceres_problem_->AddResidualBlock(cost, nullptr, parameters_[edge.from.value()].data(),
                                     parameters_[edge.to.value()].data());
  }
  if (problem_.fixed.empty()) {
    if (!parameters_.empty()) ceres_problem_->SetParameterBlockConstant(parameters_[0].data());
  } else {
    for (NodeId id : problem_.fixed) {
      ceres_problem_->SetParameterBlockConstant(parameters_[id.value()].data());
    }
  }
}

Se2Optimizer::~Se2Optimizer() = default;

Se2OptimizerSummary Se2Optimizer::Solve() {
  ceres::Solver::Options o;
  o.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  o.sparse_linear_algebra_library_type =
      options_.sparse_library == Se2OptimizerOptions::SparseLibrary::kSuiteSparse
          ? ceres::SUITE_SPARSE
          : ceres::EIGEN_SPARSE;
  o.minimizer_type = ceres::TRUST_REGION;
  o.trust_region_strategy_type = options_.method == Se2OptimizerOptions::Method::kDogleg
                                     ? ceres::DOGLEG
                                     : ceres::LEVENBERG_MARQUARDT;
  o.initial_trust_region_radius = options_.initial_trust_region_radius;
  o.max_trust_region_radius = std::max(1e16, options_.initial_trust_region_radius);
  o.max_num_iterations = options_.max_iterations;
  o.function_tolerance = options_.function_tolerance;
  o.gradient_tolerance = options_.gradient_tolerance;
  o.parameter_tolerance = options_.parameter_tolerance;
  o.num_threads = options_.num_threads;
  o.logging_type = ceres::SILENT;
  o.minimizer_progress_to_stdout = false;

  Se2OptimizerSummary summary;
  summary.initial_chi2 = Chi2();
  ceres::Solver::Summary ceres_summary;
  const auto start = std::chrono::steady_clock::now();
  ceres::Solve(o, ceres_problem_.get(), &ceres_summary);
  summary.solve_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  for (auto& block : parameters_) block[2] = WrapAngle(block[2]);
  summary.final_chi2 = Chi2();
  summary.iterations = static_cast<int>(ceres_summary.iterations.size()) - 1;
  summary.message = ceres_summary.message;
  switch (ceres_summary.termination_type) {
    case ceres::CONVERGENCE:
      summary.termination = "CONVERGENCE";
      summary.converged = true;
      break;
    case ceres::NO_CONVERGENCE:
      summary.termination = "NO_CONVERGENCE";
      break;
    default:
      summary.termination = "FAILURE";
      break;
  }
  return summary;
}

absl::Status Se2Optimizer::SetPoses(const std::vector<Pose2>& poses) {
  if (poses.size() != parameters_.size()) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "%d warm-start poses for a problem of %d nodes", poses.size(), parameters_.size()));
  }
  for (size_t k = 0; k < poses.size(); ++k) {
    parameters_[k] = {poses[k].x, poses[k].y, poses[k].theta};
  }
  return absl::OkStatus();
}

std::vector<Pose2> Se2Optimizer::poses() const {
  std::vector<Pose2> out(parameters_.size());
  for (size_t k = 0; k < parameters_.size(); ++k) {
    out[k] = {parameters_[k][0], parameters_[k][1], WrapAngle(parameters_[k][2])};
  }
  return out;
}

double Se2Optimizer::Chi2() const { return Se2Chi2(problem_, poses()); }

namespace {

// The Levenberg-Marquardt solve on Se2GaussNewton: every edge active, the
// gauge (problem.fixed, else node 0) held.
absl::StatusOr<Se2OptimizerResult> OptimizeOnGaussNewton(const Se2Problem& problem,
                                                         const Se2OptimizerOptions& options) {
  Se2OptimizerResult result;
  result.poses = InitialSe2Poses(problem, options.initialization);
  const int n = problem.num_nodes();
  std::vector<bool> held(static_cast<size_t>(n), false);
  if (problem.fixed.empty()) {
    if (n > 0) held[0] = true;
  } else {
    for (NodeId id : problem.fixed) held[static_cast<size_t>(id.value())] = true;
  }
  std::vector<int> active(problem.edges.size());
  for (size_t k = 0; k < active.size(); ++k) active[k] = static_cast<int>(k);
  Se2GaussNewton solver;
  const auto start = std::chrono::steady_clock::now();
  absl::StatusOr<Se2GaussNewtonSummary> solved = solver.Solve(
      problem.edges, active, held, Se2GaussNewtonOptions::From(options), &result.poses);
  if (!solved.ok()) return solved.status();
  Se2OptimizerSummary& summary = result.summary;
  summary.solve_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // Se2GaussNewton wraps only the variables' headings; a held node or one no
  // edge touches keeps its pose, wrapped here as Se2Optimizer::poses() does.
  for (Pose2& pose : result.poses) pose.theta = WrapAngle(pose.theta);
  summary.initial_chi2 = solved->initial_chi2;
  summary.final_chi2 = solved->final_chi2;
  summary.iterations = solved->iterations;
  summary.converged = solved->converged;
  summary.termination = solved->converged ? "CONVERGENCE" : "NO_CONVERGENCE";
  summary.message = "Se2GaussNewton";
  return result;
}

}  // namespace

absl::StatusOr<Se2OptimizerResult> OptimizeSe2(const Se2Problem& problem,
                                               const Se2OptimizerOptions& options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  if (options.backend == Se2OptimizerOptions::Backend::kGaussNewton &&
      options.method == Se2OptimizerOptions::Method::kLevenbergMarquardt &&
      options.analytic_jacobian) {
    if (absl::Status s = problem.Validate(); !s.ok()) return s;
    return OptimizeOnGaussNewton(problem, options);
  }
  absl::StatusOr<std::unique_ptr<Se2Optimizer>> optimizer = Se2Optimizer::Create(problem, options);
  if (!optimizer.ok()) return optimizer.status();
  Se2OptimizerResult result;
  result.summary = (*optimizer)->Solve();
  result.poses = (*optimizer)->poses();
  result.summary.message = "Ceres: " + result.summary.message;
  return result;
}

}  // namespace loopmap
