// SolveSe2Robust: SE(2) pose-graph least squares in g2o's EDGE_SE2 convention
// (se2_problem.h) with a robust kernel on LOOP edges only; odometry edges
// (kind kOdometry, to == from + 1) are never kernelled (ALGORITHMS.md §6).
//
//   kNone    plain least squares (the reference).
//   kHuber   ceres::HuberLoss; quadratic up to chi2 = kernel_width, linear in
//            the residual norm beyond.
//   kCauchy  ceres::CauchyLoss with the same width.
//   kDcs     Dynamic Covariance Scaling (Agarwal et al. ICRA 2013): per loop
//            s = min(1, 2 Phi / (Phi + chi2)), contribution s^2 chi2, as an
//            IRLS weight recomputed at every evaluation (g2o's
//            RobustKernelDCS: rho = s^2 chi2, rho' = s^2, rho'' = 0);
//            Phi = kernel_width (default 1, the paper's).
//   kGncTls  Graduated non-convexity with the truncated-least-squares
//            surrogate (Yang, Antonante, Tzoumas, Carlone, RA-L 2020): outer
//            weighted-LS solves, weights from the closed-form GNC-TLS rule with
//            threshold chi2 = kernel_width, mu grown by gnc_mu_factor until the
//            weights are binary. Loops with final weight < 0.5 are outliers.
//
// kernel_width is always in chi2 units (e^T Omega e), so one number means the
// same for every kernel; Huber/Cauchy get sqrt(width) as Ceres' residual
// scale.
//
// Guarantees: deterministic; the input problem is not modified; weights[k] is
// the final effective weight of edge k (1 for odometry, rho' at the solution
// for loops, the GNC weight for kGncTls). An unconverged solve is a result,
// not an error. Thread-safety: pure function; concurrent calls are safe.
#ifndef LOOPMAP_CORE_GRAPH_OPTIMIZER_ROBUST_SE2_SOLVER_H_
#define LOOPMAP_CORE_GRAPH_OPTIMIZER_ROBUST_SE2_SOLVER_H_

#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "core/graph/optimizer/se2_optimizer.h"
#include "core/graph/optimizer/se2_problem.h"

namespace loopmap {

enum class RobustKernel { kNone = 0, kHuber = 1, kCauchy = 2, kDcs = 3, kGncTls = 4 };

// "none", "huber", "cauchy", "dcs", "gnc-tls"; INVALID_ARGUMENT otherwise.
absl::StatusOr<RobustKernel> ParseRobustKernel(std::string_view name);
std::string_view RobustKernelName(RobustKernel kernel);

struct RobustSolveOptions {
  // Default kDcs: exact on M3500 with the outliers a gate lets through (see
  // outlier_rejection.h for the measurements).
  RobustKernel kernel = RobustKernel::kDcs;
  // Default 1.0 (chi2 units). DCS Phi; Huber/Cauchy bend at chi2 = width;
  // GNC-TLS truncates at chi2 = width (use a chi2_3 quantile there, e.g.
  // 11.34 = chi2_3(0.99)). Smaller rejects more, including true loops whose
  // covariance is optimistic.
  double kernel_width = 1.0;
  // Default 1.4 (Yang et al.). GNC's mu growth per outer step; larger is
  // faster and less robust.
  double gnc_mu_factor = 1.4;
  // Default 50. Upper bound on GNC outer steps.
  int gnc_max_steps = 50;
  // Default 10. Ceres iterations per GNC outer step (warm-started; a few
  // suffice because the weights change little between steps).
  int gnc_inner_iterations = 10;
  // Solver settings (method, tolerances, initialisation, threads).
  // `solver.initialization` is used unless `initial_poses` is given.
  Se2OptimizerOptions solver;

  absl::Status Validate() const;
};

struct RobustSolveResult {
  std::vector<Pose2> poses;
  std::vector<double> weights;  // Per edge of the input problem.
  double final_chi2 = 0.0;      // Unweighted g2o chi2 over ALL edges.
  int iterations = 0;           // Ceres iterations, summed over GNC steps.
  int gnc_steps = 0;            // 0 unless kGncTls.
  double solve_seconds = 0.0;   // Wall time of all ceres::Solve calls.
  bool converged = false;
};

// INVALID_ARGUMENT for an invalid problem or options, or initial_poses of the
// wrong size. `initial_poses` (optional) warm-starts the solve.
absl::StatusOr<RobustSolveResult> SolveSe2Robust(const Se2Problem& problem,
                                                 const RobustSolveOptions& options = {},
                                                 const std::vector<Pose2>* initial_poses = nullptr);

// True for the edges the robust back end treats as odometry.
inline bool IsOdometryEdge(const Se2Edge& edge) {
  return edge.kind == EdgeKind::kOdometry && edge.to.value() == edge.from.value() + 1;
}

}  // namespace loopmap

#endif  // LOOPMAP_CORE_GRAPH_OPTIMIZER_ROBUST_SE2_SOLVER_H_
