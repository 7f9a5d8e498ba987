// Se2GaussNewton: warm Gauss-Newton solves of a g2o EDGE_SE2 pose graph
// (se2_problem.h) over a chosen subset of its edges, with chosen nodes held
// constant, that keep the symbolic factorisation between solves.
//
// Why not Ceres: outlier rejection (outlier_rejection.h) solves the same
// graph again and again from a good start with a few loops more or fewer.
// Each Ceres solve builds its problem, program and Jacobian structure and
// runs the symbolic factorisation (AMD and the elimination tree) anew, which
// on M3500 costs as much as several of its iterations
// (bench/pose_graph_bench: loopmap_gauss_newton beside the Ceres solvers).
// Here the block pattern of the normal equations, its fill-reducing order
// (AMD over the nodes, elimination_ordering.h) and the symbolic factorisation
// are built once and reused by every solve whose edges fit the pattern (a
// quarantined loop leaves zeros behind; only a readmitted one that adds a
// block forces a new analysis), and an iteration is linearisation straight
// into the kept matrix, a numeric LDL^T (Eigen's simplicial, natural order
// over the pre-ordered matrix) and two triangular solves.
//
// The iteration is Ceres 2.1's trust-region Levenberg-Marquardt with Jacobi
// scaling, step for step (its damping, step acceptance, radius updates and
// termination tests, in its order; with the default radius of 1e12 the
// steps are Gauss-Newton's), so a solve follows Ceres' iterates to
// round-off and stops where Ceres stops: a solve of the same edges from the
// same start matches SolveSe2Robust (kNone) to ~1e-10 m with the same
// iteration count (se2_gauss_newton_test.cc). The walk of
// incremental_loop_gate.h is sensitive to where a capped solve stops, so
// "close to Ceres" would not do.
//
// Guarantees: deterministic; held nodes keep their poses bit for bit; a node
// no active edge touches is not a variable and keeps its pose; headings of
// the variables come back wrapped to (-pi, pi]. An unconverged solve is a
// result (Se2GaussNewtonSummary), not an error. Thread-safety: an instance
// is not thread-safe (Solve mutates the cached pattern); instances are
// independent.
#ifndef LOOPMAP_CORE_GRAPH_OPTIMIZER_SE2_GAUSS_NEWTON_H_
#define LOOPMAP_CORE_GRAPH_OPTIMIZER_SE2_GAUSS_NEWTON_H_

#include <memory>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/graph/optimizer/se2_optimizer.h"
#include "core/graph/optimizer/se2_problem.h"

namespace loopmap {

struct Se2GaussNewtonOptions {
  // Default 100. Upper bound on iterations (steps tried, rejected ones too).
  int max_iterations = 100;
  // Default 1e-8 (Se2OptimizerOptions'). Stop after a step that lowers the
  // cost by less than this fraction of it.
  double function_tolerance = 1e-8;
  // Default 1e-10 (Se2OptimizerOptions'). Stop, without applying it, when
  // |step| <= parameter_tolerance * (|x| + parameter_tolerance) (from the
  // second step on, as in Ceres).
  double parameter_tolerance = 1e-10;
  // Default 1e-12 (Se2OptimizerOptions'). Stop when max |gradient| is below.
  double gradient_tolerance = 1e-12;
  // Default 1e12 and 1e16 (Se2OptimizerOptions' and Ceres' defaults). The
  // Levenberg-Marquardt radius: the damping is the scaled diagonal over it,
  // so 1e12 makes the steps Gauss-Newton's.
  double initial_trust_region_radius = 1e12;
  double max_trust_region_radius = 1e16;

  // INVALID_ARGUMENT naming the field when a value is out of range.
  absl::Status Validate() const;

  // The Levenberg-Marquardt settings of `options` (iterations, tolerances,
  // trust region), so a solve here stops where Se2Optimizer's would; its
  // method, sparse library, threads and initialisation do not apply.
  static Se2GaussNewtonOptions From(const Se2OptimizerOptions& options);
};

struct Se2GaussNewtonSummary {
  int iterations = 0;           // Steps tried (Ceres' iterations).
  bool converged = false;       // A tolerance was met before max_iterations.
  bool reused_pattern = false;  // The symbolic factorisation was reused.
  int variables = 0;            // Nodes solved for.
  double initial_chi2 = 0.0;    // sum e^T Omega e over the active edges ...
  double final_chi2 = 0.0;      // ... before and after.
};

class Se2GaussNewton {
 public:
  Se2GaussNewton();
  ~Se2GaussNewton();
  Se2GaussNewton(Se2GaussNewton&&) noexcept;
  Se2GaussNewton& operator=(Se2GaussNewton&&) noexcept;

  // Minimises sum e^T Omega e over edges[k] for k in `active` (each once),
  // from and into `poses`, holding every node with held[node]. `held` and
  // `poses` have one entry per node. The pattern is kept when it has exactly
  // these variables and a block for every active edge; otherwise it is
  // rebuilt into the memory the last one used (a new analysis is not free,
  // and a first factorisation into fresh memory pays a page fault per page on
  // top). INVALID_ARGUMENT for an index out of range or naming an unknown
  // node, sizes that disagree, or options out of range.
  absl::StatusOr<Se2GaussNewtonSummary> Solve(const std::vector<Se2Edge>& edges,
                                              const std::vector<int>& active,
                                              const std::vector<bool>& held,
                                              const Se2GaussNewtonOptions& options,
                                              std::vector<Pose2>* poses);

 private:
  struct Pattern;
  std::unique_ptr<Pattern> pattern_;
};

}  // namespace loopmap

#endif  // LOOPMAP_CORE_GRAPH_OPTIMIZER_SE2_GAUSS_NEWTON_H_
