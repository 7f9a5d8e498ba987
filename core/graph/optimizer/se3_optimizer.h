// Se3Optimizer: 3-D pose-graph optimisation on Ceres in g2o's EDGE_SE3:QUAT
// convention (se3_problem.h), for the 3-D benchmark files (sphere2500,
// torus3D).
//
// Each pose is a translation block (3) and a quaternion block (4, Eigen's
// x, y, z, w order) on ceres::EigenQuaternionManifold, so quaternions stay
// unit; the residual is automatic-differentiated (Se3EdgeResidual below, the
// error written once). The gauge is problem.fixed (default node 0) held
// constant. The first Solve starts from a spanning-tree guess unless
// `initialize_from_problem` is set.
//
// Guarantees and thread-safety as Se2Optimizer: results, not errors, for
// non-convergence; not thread-safe per instance.
#ifndef LOOPMAP_CORE_GRAPH_OPTIMIZER_SE3_OPTIMIZER_H_
#define LOOPMAP_CORE_GRAPH_OPTIMIZER_SE3_OPTIMIZER_H_

#include <vector>

#include "absl/status/statusor.h"
#include "core/graph/optimizer/se2_optimizer.h"
#include "core/graph/optimizer/se3_problem.h"

namespace loopmap {

struct Se3OptimizerOptions {
  // Default false: start from the breadth-first spanning tree over all edges.
  // True keeps problem.poses (e.g. the file's vertices).
  bool initialize_from_problem = false;
  // Default 1e12 (Gauss-Newton-like LM; see se2_optimizer.h).
  double initial_trust_region_radius = 1e12;
  // Default 100.
  int max_iterations = 100;
  // Default 1e-8 (relative cost change).
  double function_tolerance = 1e-8;
  // Default 1.
  int num_threads = 1;

  absl::Status Validate() const;
};

struct Se3OptimizerResult {
  std::vector<Pose3> poses;
  Se2OptimizerSummary summary;  // Same fields; chi2 in g2o's SE3 convention.
};

// INVALID_ARGUMENT for an invalid problem or options.
absl::StatusOr<Se3OptimizerResult> OptimizeSe3(const Se3Problem& problem,
                                               const Se3OptimizerOptions& options = {});

}  // namespace loopmap

#endif  // LOOPMAP_CORE_GRAPH_OPTIMIZER_SE3_OPTIMIZER_H_
