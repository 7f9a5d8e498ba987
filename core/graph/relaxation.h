// Relax: the global relaxation of Duckett, Marsland & Shapiro (ICRA 2000,
// Autonomous Robots 2002) as the Lui & Jarvis map uses it after a committed loop
// closure (ALGORITHMS.md §2, 20 sweeps).
//
// Every node except node 0 (the gauge anchor, never moved) is repeatedly moved
// to where its neighbours think it is. For an edge j -> i with measurement
// T_j_i, neighbour j places i at Compose(T_world_j, T_j_i); for the same edge
// seen from j, i places j at Compose(T_world_i, Inverse(T_j_i)). With
// v' = max(v_j + v_edge, min_variance) per neighbour estimate:
//     x_i     <- sum(x'_ji / v'_ji) / sum(1 / v'_ji)         (weighted mean)
//     v_i     <- max(n_i / sum(1 / v'_ji), min_variance)       (harmonic mean)
//     theta_i <- theta_i + sum(w * wrap(theta'_ji - theta_i)) / sum(w),
//                w = 1 / max(theta_sigma_edge, min_theta_sigma)^2
// Sweeps are Gauss-Seidel in node order (updated neighbours are used at once).
// The harmonic-mean variance (not the information sum 1/sum(1/v')) keeps
// variances from shrinking without bound over repeated sweeps.
//
// Guarantees: node 0 is bit-for-bit unchanged; every relaxed node's variance is
// >= min_variance; every heading written back is wrapped to (-pi, pi]; nodes
// without valid edges are unchanged; a graph whose edges agree exactly with its
// poses (e.g. pure dead-reckoned odometry, no loops) keeps its poses to rounding (variances
// still follow the harmonic rule). Deterministic. Cost O(N + E) per sweep.
//
// Convergence: with fixed orientation this is Gauss-Seidel on a weighted graph
// Laplacian, which converges for a connected anchored graph but slowly around
// large loops (roughly O(loop length) sweeps); 20 sweeps leave a residual on
// long loops, reported in RelaxationSummary::final_max_step_m. With orientation
// the problem is non-linear and has no global guarantee.
//
// Thread-safety: Relax mutates only its argument; distinct graphs may be
// relaxed concurrently.
#ifndef LOOPMAP_CORE_GRAPH_RELAXATION_H_
#define LOOPMAP_CORE_GRAPH_RELAXATION_H_

#include "absl/status/status.h"
#include "core/graph/pose_graph.h"

namespace loopmap {

struct RelaxationOptions {
  // Default 20 (Lui & Jarvis). Number of full Gauss-Seidel sweeps. More sweeps
  // spread a loop's error further around it; cost is linear in the count.
  int iterations = 20;
  // Default true (Duckett 2002). Also relax headings. False reproduces the 2000
  // paper (compass-fixed orientation): only positions and variances move, and
  // the update is linear with guaranteed convergence.
  bool relax_orientation = true;
  // Default 1e-3 m. Floor on every neighbour estimate's variance v' and on every
  // relaxed node's variance, so weights stay finite and no node other than the
  // anchor becomes infinitely certain. Larger floors flatten the weighting.
  double min_variance = 1e-3;
  // Default 1e-3 rad. Floor on an edge's theta_sigma when weighting headings, so
  // a zero-sigma edge cannot get infinite weight.
  double min_theta_sigma = 1e-3;
  // Default 0 (disabled). Stop before `iterations` sweeps once a sweep moves no
  // node by more than this many metres and no heading by more than
  // convergence_tolerance_rad. Saves time on already-consistent graphs.
  double convergence_tolerance_m = 0.0;
  // Default 0 (disabled). Heading part of the early-stop test above.
  double convergence_tolerance_rad = 0.0;

  // INVALID_ARGUMENT unless iterations >= 0, min_variance > 0,
  // min_theta_sigma > 0 and both tolerances >= 0 (all finite).
  absl::Status Validate() const;
};

// What a Relax call did. Corrections are relative to the graph as passed in.
struct RelaxationSummary {
  int iterations = 0;                       // Sweeps actually performed.
  double max_correction_m = 0.0;            // Largest position change of any node.
  double mean_correction_m = 0.0;           // Mean position change over all nodes.
  double max_heading_correction_rad = 0.0;  // Largest |wrapped heading change|.
  // Largest position / heading move during the last sweep: the convergence
  // residual. Near 0 means converged; large values after 20 sweeps are the
  // method's known slowness on long loops, not a failure.
  double final_max_step_m = 0.0;
  double final_max_heading_step_rad = 0.0;
  // Edges skipped because they violate ValidatePoseGraph (missing endpoint,
  // self-loop, non-finite values). Always 0 for a valid graph.
  int ignored_edges = 0;
};

// Relaxes `graph` in place. Precondition: options.Validate() is OK (otherwise
// the graph is left untouched and the summary reports 0 iterations). The graph
// should satisfy ValidatePoseGraph; edges that do not are ignored and counted.
RelaxationSummary Relax(PoseGraph& graph, const RelaxationOptions& options);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_GRAPH_RELAXATION_H_
