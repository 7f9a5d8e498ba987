#include "core/graph/optimizer/robust_se2_solver.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <memory>

#include "absl/strings/str_format.h"
#include "ceres/ceres.h"
#include "core/graph/optimizer/se2_edge_cost.h"
#include "core/graph/optimizer/se2_initialization.h"

namespace loopmap {
namespace {

// DCS as an IRLS weight (g2o's RobustKernelDCS). Ceres' cost is rho / 2 with
// s = |r|^2 = chi2 of the edge.
class DcsLoss final : public ceres::LossFunction {
 public:
  explicit DcsLoss(double phi) : phi_(phi) {}
  void Evaluate(double s, double rho[3]) const override {
    const double scale = std::min(1.0, 2.0 * phi_ / (phi_ + s));
    rho[0] = scale * scale * s;
    rho[1] = scale * scale;
    rho[2] = 0.0;
  }

 private:
  double phi_;
};

// rho = w s with a weight the GNC loop changes between solves.
class WeightedLoss final : public ceres::LossFunction {
 public:
  explicit WeightedLoss(const double* weight) : weight_(weight) {}
  void Evaluate(double s, double rho[3]) const override {
    rho[0] = *weight_ * s;
    rho[1] = *weight_;
    rho[2] = 0.0;
  }

 private:
  const double* weight_;
};

ceres::Solver::Options CeresOptions(const Se2OptimizerOptions& options, int max_iterations) {
  ceres::Solver::Options o;
  o.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  o.sparse_linear_algebra_library_type =
      options.sparse_library == Se2OptimizerOptions::SparseLibrary::kSuiteSparse
          ? ceres::SUITE_SPARSE
          : ceres::EIGEN_SPARSE;
  o.trust_region_strategy_type = options.method == Se2OptimizerOptions::Method::kDogleg
                                     ? ceres::DOGLEG
                                     : ceres::LEVENBERG_MARQUARDT;
  o.initial_trust_region_radius = options.initial_trust_region_radius;
  o.max_trust_region_radius = std::max(1e16, options.initial_trust_region_radius);
  o.max_num_iterations = max_iterations;
  o.function_tolerance = options.function_tolerance;
  o.gradient_tolerance = options.gradient_tolerance;
  o.parameter_tolerance = options.parameter_tolerance;
  o.num_threads = options.num_threads;
  o.logging_type = ceres::SILENT;
  return o;
}

// The GNC-TLS weight of a loop with squared residual r2 (Yang et al. 2020, eq. 14).
double GncTlsWeight(double r2, double c2, double mu) {
  if (r2 >= (mu + 1.0) / mu * c2) return 0.0;
  if (r2 <= mu / (mu + 1.0) * c2) return 1.0;
  return std::clamp(std::sqrt(c2 * mu * (mu + 1.0) / r2) - mu, 0.0, 1.0);
}

}  // namespace

absl::StatusOr<RobustKernel> ParseRobustKernel(std::string_view name) {
  for (RobustKernel k : {RobustKernel::kNone, RobustKernel::kHuber, RobustKernel::kCauchy,
                         RobustKernel::kDcs, RobustKernel::kGncTls}) {
    if (name == RobustKernelName(k)) return k;
  }
  return absl::InvalidArgumentError(absl::StrFormat(
      "unknown robust kernel \"%s\" (none, huber, cauchy, dcs, gnc-tls)", std::string(name)));
}

std::string_view RobustKernelName(RobustKernel kernel) {
  switch (kernel) {
    case RobustKernel::kNone:
      return "none";
    case RobustKernel::kHuber:
      return "huber";
    case RobustKernel::kCauchy:
      return "cauchy";
    case RobustKernel::kDcs:
      return "dcs";
    case RobustKernel::kGncTls:
      return "gnc-tls";
  }
  return "unknown";
}

absl::Status RobustSolveOptions::Validate() const {
  if (static_cast<int>(kernel) < 0 || static_cast<int>(kernel) > 4) {
    return absl::InvalidArgumentError("RobustSolveOptions.kernel is not a known kernel");
  }
  if (!(kernel_width > 0.0) || !std::isfinite(kernel_width)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "RobustSolveOptions.kernel_width must be finite and > 0, got %g", kernel_width));
  }
  if (!(gnc_mu_factor > 1.0) || !std::isfinite(gnc_mu_factor)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("RobustSolveOptions.gnc_mu_factor must be > 1, got %g", gnc_mu_factor));
  }
  if (gnc_max_steps < 1 || gnc_inner_iterations < 1) {
    return absl::InvalidArgumentError(
        "RobustSolveOptions.gnc_max_steps and gnc_inner_iterations must be >= 1");
  }
  return solver.Validate();
}

absl::StatusOr<RobustSolveResult> SolveSe2Robust(const Se2Problem& problem,
                                                 const RobustSolveOptions& options,
                                                 const std::vector<Pose2>* initial_poses) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  if (absl::Status s = problem.Validate(); !s.ok()) return s;
  if (initial_poses != nullptr && initial_poses->size() != problem.poses.size()) {
    return absl::InvalidArgumentError(absl::StrFormat("%d initial poses for a problem of %d nodes",
                                                      initial_poses->size(), problem.poses.size()));
  }
  const std::vector<Pose2> initial = initial_poses != nullptr
                                         ? *initial_poses
                                         : InitialSe2Poses(problem, options.solver.initialization);
  std::vector<std::array<double, 3>> parameters(initial.size());
  for (size_t k = 0; k < initial.size(); ++k) {
    parameters[k] = {initial[k].x, initial[k].y, initial[k].theta};
  }
  const size_t num_edges = problem.edges.size();
  RobustSolveResult result;
  result.weights.assign(num_edges, 1.0);

  ceres::Problem::Options problem_options;
  problem_options.enable_fast_removal = false;
  ceres::Problem ceres_problem(problem_options);
  for (auto& block : parameters) ceres_problem.AddParameterBlock(block.data(), 3);
  std::vector<ceres::ResidualBlockId> blocks(num_edges);
  for (size_t k = 0; k < num_edges; ++k) {
    const Se2Edge& edge = problem.edges[k];
    ceres::LossFunction* loss = nullptr;
    if (!IsOdometryEdge(edge)) {
      switch (options.kernel) {
        case RobustKernel::kNone:
          break;
        case RobustKernel::kHuber:
          loss = new ceres::HuberLoss(std::sqrt(options.kernel_width));
          break;
        case RobustKernel::kCauchy:
          loss = new ceres::CauchyLoss(std::sqrt(options.kernel_width));
          break;
        case RobustKernel::kDcs:
          loss = new DcsLoss(options.kernel_width);
          break;
        case RobustKernel::kGncTls:
          loss = new WeightedLoss(&result.weights[k]);
          break;
      }
    }
    blocks[k] = ceres_problem.AddResidualBlock(new Se2EdgeAnalyticCost(edge), loss,
                                               parameters[edge.from.value()].data(),
                                               parameters[edge.to.value()].data());
  }
  if (problem.fixed.empty()) {
    if (!parameters.empty()) ceres_problem.SetParameterBlockConstant(parameters[0].data());
  } else {
    for (NodeId id : problem.fixed) {
      ceres_problem.SetParameterBlockConstant(parameters[id.value()].data());
    }
  }
  auto poses = [&] {
    std::vector<Pose2> out(parameters.size());
    for (size_t k = 0; k < parameters.size(); ++k) {
      out[k] = {parameters[k][0], parameters[k][1], WrapAngle(parameters[k][2])};
    }
    return out;
  };
  auto solve = [&](int max_iterations) {
    ceres::Solver::Summary summary;
    const auto start = std::chrono::steady_clock::now();
    ceres::Solve(CeresOptions(options.solver, max_iterations), &ceres_problem, &summary);
    result.solve_seconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    result.iterations += static_cast<int>(summary.iterations.size()) - 1;
    result.converged = summary.termination_type == ceres::CONVERGENCE;
  };

  if (options.kernel != RobustKernel::kGncTls) {
    solve(options.solver.max_iterations);
  } else {
    // Step 0: least squares (mu -> 0 is the convex surrogate). Then grow mu.
    const double c2 = options.kernel_width;
    solve(options.solver.max_iterations);
    std::vector<double> chi2(num_edges, 0.0);
    auto update_chi2 = [&] {
      const std::vector<Pose2> x = poses();
      double max_chi2 = 0.0;
      for (size_t k = 0; k < num_edges; ++k) {
        if (IsOdometryEdge(problem.edges[k])) continue;
        chi2[k] = Se2EdgeChi2(problem.edges[k], x);
        max_chi2 = std::max(max_chi2, chi2[k]);
      }
      return max_chi2;
    };
    const double max_chi2 = update_chi2();
    if (max_chi2 > c2) {
      double mu = c2 / std::max(2.0 * max_chi2 - c2, 1e-12);
      for (int step = 0; step < options.gnc_max_steps; ++step) {
        ++result.gnc_steps;
        bool binary = true;
        for (size_t k = 0; k < num_edges; ++k) {
          if (IsOdometryEdge(problem.edges[k])) continue;
          result.weights[k] = GncTlsWeight(chi2[k], c2, mu);
          if (result.weights[k] > 1e-6 && result.weights[k] < 1.0 - 1e-6) binary = false;
        }
        solve(options.gnc_inner_iterations);
        update_chi2();
        if (binary && step > 0) break;
        mu *= options.gnc_mu_factor;
      }
      for (size_t k = 0; k < num_edges; ++k) {
        if (IsOdometryEdge(problem.edges[k])) continue;
        result.weights[k] = result.weights[k] >= 0.5 ? 1.0 : 0.0;
      }
    }
  }

  result.poses = poses();
  result.final_chi2 = Se2Chi2(problem, result.poses);
  if (options.kernel != RobustKernel::kGncTls && options.kernel != RobustKernel::kNone) {
    for (size_t k = 0; k < num_edges; ++k) {
      if (IsOdometryEdge(problem.edges[k])) continue;
      double rho[3] = {0, 0, 0};
      const double s = Se2EdgeChi2(problem.edges[k], result.poses);
      const ceres::LossFunction* loss = ceres_problem.GetLossFunctionForResidualBlock(blocks[k]);
      if (loss != nullptr) loss->Evaluate(s, rho);
      result.weights[k] = loss != nullptr ? rho[1] : 1.0;
    }
  }
  return result;
}

}  // namespace loopmap
