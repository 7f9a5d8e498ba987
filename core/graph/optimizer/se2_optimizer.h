// Se2Optimizer: least-squares SE(2) pose-graph optimisation on Ceres, in g2o's
// EDGE_SE2 convention (se2_problem.h), with an analytic Jacobian.
//
// The Ceres problem (one 3-vector block per node, one cost per edge) is built
// once at Create and reused by every Solve, so a warm re-solve after SetPoses
// pays no problem set-up. The gauge is fixed by holding problem.fixed (default:
// node 0) constant.
//
// Solver choice matters (ALGORITHMS.md §7): Levenberg-Marquardt from Ceres'
// default trust radius (1e4) stalls on city10000 at chi2 1484.69 from the
// file's guess, while Gauss-Newton reaches 511.985. The default here is LM with
// an initial trust radius of 1e12, which makes the first steps Gauss-Newton
// steps (the LM diagonal is scaled by 1/radius) and keeps LM's step rejection
// as a safety net; it is also faster than 1e4 on M3500 (bench/pose_graph_bench:
// ceres_default against ceres_tuned, the two radii). Ceres' line-search
// minimiser offers no Gauss-Newton direction, so that is the closest choice.
//
// Guarantees: an expected outcome (did not converge, hit the iteration cap) is
// reported in Se2OptimizerSummary, not as an error; errors are only invalid
// input. poses() headings are wrapped to (-pi, pi]; fixed nodes keep their
// poses bit for bit.
//
// OptimizeSe2, the one-shot entry point the CLI and the server's batch solve
// use, runs the same Levenberg-Marquardt iteration on Se2GaussNewton
// (se2_gauss_newton.h) by default: it takes Ceres' iterates step for step
// without Ceres' problem and program set-up, so it stops at the same optimum
// in about half the time (bench/pose_graph_bench: optimize_default against
// optimize_ceres). Se2OptimizerOptions::backend kCeres keeps Ceres.
//
// Thread-safety: a Se2Optimizer is not thread-safe (Solve mutates its state);
// use one per thread or guard it. Distinct instances are independent.
#ifndef LOOPMAP_CORE_GRAPH_OPTIMIZER_SE2_OPTIMIZER_H_
#define LOOPMAP_CORE_GRAPH_OPTIMIZER_SE2_OPTIMIZER_H_

#include <array>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/graph/optimizer/se2_initialization.h"
#include "core/graph/optimizer/se2_problem.h"

namespace ceres {
class Problem;
}

namespace loopmap {

struct Se2OptimizerOptions {
  enum class Method {
    // Trust-region Levenberg-Marquardt (with a huge radius: Gauss-Newton).
    kLevenbergMarquardt = 1,
    // Trust-region Powell's dogleg; similar here, sometimes fewer iterations.
    kDogleg = 2,
  };
  enum class SparseLibrary { kSuiteSparse = 1, kEigenSparse = 2 };
  // Which implementation OptimizeSe2 runs. Se2Optimizer itself is always
  // Ceres.
  enum class Backend {
    // Se2GaussNewton: Ceres' Levenberg-Marquardt iterates, the normal
    // equations built in place, Eigen's simplicial LDL^T. Exact for
    // kLevenbergMarquardt with the analytic Jacobian; method kDogleg or
    // analytic_jacobian false solve on Ceres, and sparse_library and
    // num_threads do not apply.
    kGaussNewton = 1,
    // Ceres, as Se2Optimizer.
    kCeres = 2,
  };

  // Default kGaussNewton (see the header comment).
  Backend backend = Backend::kGaussNewton;

  // Default kLevenbergMarquardt (see the header comment).
  Method method = Method::kLevenbergMarquardt;
  // Default kSuiteSparse (CHOLMOD supernodal with AMD ordering). Both run
  // SPARSE_NORMAL_CHOLESKY; Eigen's simplicial LLT is competitive on small
  // graphs and slower on large ones.
  SparseLibrary sparse_library = SparseLibrary::kSuiteSparse;
  // Default 1e12. Ceres' own default 1e4 damps the first steps heavily: on
  // M3500 it needs several times the time (bench/pose_graph_bench), on
  // city10000 it can stall in a local minimum (the trap
  // standard_graphs_eval_test guards).
  double initial_trust_region_radius = 1e12;
  // Default 100. Upper bound on outer iterations; a solve that hits it reports
  // termination "NO_CONVERGENCE" and keeps its best poses.
  int max_iterations = 100;
  // Default 1e-8. Stop when |delta cost| / cost falls below this. Ceres' 1e-6
  // stops up to ~5e-7 relative above the optimum (intel); 1e-8 reaches it to
  // ~1e-8 on the standard graphs for at most one extra iteration.
  double function_tolerance = 1e-8;
  // Default 1e-12. Stop when the max-norm of the projected gradient is below.
  double gradient_tolerance = 1e-12;
  // Default 1e-10. Stop when the step is this small relative to the poses.
  double parameter_tolerance = 1e-10;
  // Default 1. Threads for residual/Jacobian evaluation. The factorisation is
  // single-threaded either way; more threads help only big graphs.
  int num_threads = 1;
  // Default kSpanningTree. How Solve's first call initialises the poses.
  Se2Initialization initialization = Se2Initialization::kSpanningTree;
  // Default true. False uses the autodiff residual (same maths; for testing
  // and benchmarking only; slower to evaluate: bench/pose_graph_bench's
  // ceres_* solvers use the autodiff residual).
  bool analytic_jacobian = true;

  // INVALID_ARGUMENT naming the field when a value is out of range.
  absl::Status Validate() const;
};

struct Se2OptimizerSummary {
  double initial_chi2 = 0.0;   // sum e^T Omega e before the solve (g2o's chi2).
  double final_chi2 = 0.0;     // ... after.
  int iterations = 0;          // Ceres iterations (successful and not).
  double solve_seconds = 0.0;  // Wall time of ceres::Solve.
  std::string termination;     // "CONVERGENCE", "NO_CONVERGENCE" or "FAILURE".
  std::string message;         // Ceres' reason, for logs.
  bool converged = false;      // termination == CONVERGENCE.
};

class Se2Optimizer {
 public:
  // INVALID_ARGUMENT if `problem` or `options` is invalid.
  static absl::StatusOr<std::unique_ptr<Se2Optimizer>> Create(const Se2Problem& problem,
                                                              const Se2OptimizerOptions& options);
  ~Se2Optimizer();
  Se2Optimizer(const Se2Optimizer&) = delete;
  Se2Optimizer& operator=(const Se2Optimizer&) = delete;

  // Optimises from the current poses (the initialisation on the first call,
  // unless SetPoses came first).
  Se2OptimizerSummary Solve();

  // Warm start: the next Solve begins here. INVALID_ARGUMENT on a size
  // mismatch. Fixed nodes take the given poses too.
  absl::Status SetPoses(const std::vector<Pose2>& poses);

  // Current estimate, headings wrapped.
  std::vector<Pose2> poses() const;
  double Chi2() const;

  const Se2OptimizerOptions& options() const { return options_; }

 private:
  Se2Optimizer(const Se2Problem& problem, const Se2OptimizerOptions& options);

  Se2Problem problem_;
  Se2OptimizerOptions options_;
  std::vector<std::array<double, 3>> parameters_;  // (x, y, theta) per node.
  std::unique_ptr<ceres::Problem> ceres_problem_;
};

// One-shot solve from options.initialization: on Se2GaussNewton unless
// options.backend, method or analytic_jacobian ask for Ceres (Create + Solve).
// summary.solve_seconds covers the iterations and, on Se2GaussNewton, its
// symbolic analysis; summary.message names the backend that ran.
struct Se2OptimizerResult {
  std::vector<Pose2> poses;
  Se2OptimizerSummary summary;
};
absl::StatusOr<Se2OptimizerResult> OptimizeSe2(const Se2Problem& problem,
                                               const Se2OptimizerOptions& options = {});

}  // namespace loopmap

#endif  // LOOPMAP_CORE_GRAPH_OPTIMIZER_SE2_OPTIMIZER_H_
