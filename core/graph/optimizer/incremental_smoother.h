// IncrementalSmoother: iSAM2-style incremental smoothing of an SE(2) pose graph
// in g2o's EDGE_SE2 convention (se2_problem.h), without Ceres: after each
// update only the part of the eliminated graph the new edges and the
// relinearized variables touch is re-eliminated (Kaess et al. 2012, "iSAM2:
// Incremental smoothing and mapping using the Bayes tree").
//
// State: per node a linearization point theta0 (x, y, theta) and a delta from
// the last linear solve; the estimate is theta0 + delta (plain coordinate
// addition, matching the Jacobian of se2_edge_linearizer.h). Node 0 is the
// gauge: it is not a variable and keeps the pose given at Create bit for bit.
// Other nodes can be anchors too (Update's new_anchors), held the same way: a
// map with several robots fixes each robot's first node, as the batch solve
// does, so a robot not yet tied to the others is a tree of its own (the
// Bayes tree is a forest) rather than a singular system.
// The linearized graph is held in a Se2BayesTree (se2_bayes_tree.h) of
// supernodal cliques.
//
// Update(new nodes, new edges):
//   1. Variables whose delta exceeds the relinearization thresholds move their
//      linearization point to the estimate, largest first and only as many
//      as keep the top within relinearize_top_budget; every variable of an
//      edge on them is affected, as is every variable of a new edge.
//   2. The cliques of the affected variables and all their ancestors (the
//      top) are removed; the edges inside the top, relinearized where their
//      points moved, the new edges and the cached marginals of the orphaned
//      subtrees are eliminated again in an AMD order of the top with the new
//      edges' variables last (elimination_ordering.h).
//   3. Back-substitution from the root, stopping where the change falls below
//      the wildfire threshold.
// Between relinearizations the estimate is that of one Gauss-Newton step from
// the linearization points, as in iSAM2; Converge runs full Gauss-Newton
// passes, which reach the batch optimum.
//
// Errors: bad input (unknown node ids, non-finite numbers, information that
// is not symmetric positive definite, a new node with no edge to the graph or
// an anchor, an anchor that is not a new node) is
// INVALID_ARGUMENT naming the edge or pose and its field, and changes nothing.
// INTERNAL means a numerical breakdown the validation cannot rule out; the
// smoother is then unusable.
//
// Thread-safety: not thread-safe (Update mutates); const methods may run
// concurrently with each other.
#ifndef LOOPMAP_CORE_GRAPH_OPTIMIZER_INCREMENTAL_SMOOTHER_H_
#define LOOPMAP_CORE_GRAPH_OPTIMIZER_INCREMENTAL_SMOOTHER_H_

#include <functional>
#include <vector>

#include "Eigen/Core"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/graph/optimizer/se2_bayes_tree.h"
#include "core/graph/optimizer/se2_edge_linearizer.h"
#include "core/graph/optimizer/se2_problem.h"

namespace loopmap {

struct IncrementalSmootherOptions {
  // Default 0.05 m. A variable is relinearized when its delta moves x or y by
  // more than this. Smaller: closer to the optimum after each update, larger
  // tops (each relinearized variable re-eliminates its neighbours' cliques up
  // to the root). +infinity disables relinearization (a purely linear smoother).
  double relinearize_translation = 0.05;
  // Default 0.05 rad. The same for the heading.
  double relinearize_rotation = 0.05;
  // Default 1. Relinearization is checked every this many updates (iSAM2's
  // relinearizeSkip); more spreads its cost, fewer keeps the estimate nearer.
  int relinearize_skip = 1;
  // Default 400 (0: no limit, iSAM2's behaviour). Relinearization adds
  // variables, largest deltas (relative to the thresholds) first, only while
  // the update's top stays within this many variables; the others wait for
  // later updates (an Update with no new nodes or edges spends idle time on
  // them). After a large loop correction most of the graph exceeds the
  // thresholds for many updates in a row, and re-eliminating all of it each
  // time costs about a full factorisation. The budget bounds that, but the
  // estimate then trails the optimum longer: 400 trades a lower p99 update time
  // for a larger gap to the optimum than no limit, and a smaller budget is
  // slower again on M3500, with a far larger gap.
  // bench/incremental_update_bench --relinearize-top-budget N measures both on
  // M3500 and city10000 (loop updates' p50 / p99 / max wall time; gap = chi2 of
  // the graph so far over the converged warm Ceres solve's, minus 1, at every
  // --baseline-every'th loop update).
  int relinearize_top_budget = 400;
  // Default 1e-3 (m and rad, max-abs). Back-substitution descends into a
  // clique only if a separator variable moved more than this in this solve.
  // 0 is exact; larger saves time deep in the tree at an approximation of
  // the same size.
  double wildfire_threshold = 1e-3;

  // INVALID_ARGUMENT naming the field when a value is out of range.
  absl::Status Validate() const;
};

struct IncrementalUpdateSummary {
  int top_variables = 0;  // Cliques re-eliminated.
  int orphans = 0;        // Subtrees reattached from their cached marginals.
  int relinearized = 0;   // Variables whose linearization point moved.
  int deferred = 0;       // Beyond the thresholds but left for later (budget).
  int solved = 0;         // Conditionals back-substituted.
};

struct IncrementalConvergeSummary {
  int passes = 0;           // Full Gauss-Newton passes run.
  double initial_chi2 = 0;  // g2o's chi2 before ...
  double final_chi2 = 0;    // ... and after.
  double last_step = 0;     // Max-abs delta of the last pass.
  bool converged = false;   // last_step <= step_tolerance.
};

class IncrementalSmoother {
 public:
  // A smoother holding node 0, fixed at `T_world_node0`.
  static absl::StatusOr<IncrementalSmoother> Create(const Pose2& T_world_node0,
                                                    const IncrementalSmootherOptions& options = {});

  // Adds nodes num_nodes() .. num_nodes() + new_poses.size() - 1 at the given
  // initial guesses and `new_edges`, which may name old and new nodes; every
  // new node needs a path to the old graph or to an anchor through the new
  // edges. `new_anchors` (new nodes only) stay fixed at their given poses.
  absl::StatusOr<IncrementalUpdateSummary> Update(const std::vector<Pose2>& new_poses,
                                                  const std::vector<Se2Edge>& new_edges,
                                                  const std::vector<NodeId>& new_anchors = {});

  // Full Gauss-Newton passes (every variable relinearized, the whole graph
  // re-eliminated in a fresh AMD order, exact back-substitution) until the
  // largest delta is at most `step_tolerance` or `max_passes` ran.
  absl::StatusOr<IncrementalConvergeSummary> Converge(int max_passes = 20,
                                                      double step_tolerance = 1e-9);

  int num_nodes() const { return static_cast<int>(theta0_.size()); }
  const std::vector<Se2Edge>& edges() const { return edges_; }
  // theta0 + delta, headings wrapped.
  Pose2 Estimate(NodeId node) const;
  std::vector<Pose2> Estimate() const;
  // g2o's chi2 of all edges at Estimate().
  double Chi2() const;

  // The linear state, for tests and diagnostics (estimate = point + delta).
  const Eigen::Vector3d& LinearizationPoint(NodeId node) const {
    return theta0_[static_cast<size_t>(node.value())];
  }
  const Eigen::Vector3d& Delta(NodeId node) const {
    return delta_[static_cast<size_t>(node.value())];
  }

 private:
  explicit IncrementalSmoother(const IncrementalSmootherOptions& options) : options_(options) {}

  absl::Status ValidateUpdate(const std::vector<Pose2>& new_poses,
                              const std::vector<Se2Edge>& new_edges,
                              const std::vector<NodeId>& new_anchors) const;
  // The edge's quadratic at the current linearization points, over its
  // endpoints that are not fixed (none, for an edge between two anchors).
  HessianFactor Linearize(int edge_index) const;
  // Moves the linearization points of the variables past the thresholds (as
  // many as the budget allows) to their estimates; `affect` receives every
  // variable whose edges must be relinearized.
  void Relinearize(const std::function<void(int64_t)>& affect, IncrementalUpdateSummary* summary);
  // Removes the top of `affected`, re-eliminates it and solves.
  absl::Status Reeliminate(const std::vector<int>& affected, const std::vector<bool>& last_var,
                           double wildfire_threshold, IncrementalUpdateSummary* summary);

  IncrementalSmootherOptions options_;
  std::vector<Eigen::Vector3d> theta0_;  // Per node.
  std::vector<Eigen::Vector3d> delta_;   // Per node; anchors' stay zero.
  std::vector<bool> fixed_;              // Per node: node 0 and the anchors.
  std::vector<Se2Edge> edges_;
  std::vector<Se2EdgeLinearizer> linearizers_;  // Per edge.
  std::vector<std::vector<int>> node_edges_;    // Edge indices per node.
  Se2BayesTree tree_;
  int updates_ = 0;
  int top_marked_ = 0;  // Variables of the current update's top so far.
};

}  // namespace loopmap

#endif  // LOOPMAP_CORE_GRAPH_OPTIMIZER_INCREMENTAL_SMOOTHER_H_
