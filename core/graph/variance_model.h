// The node and odometry-edge uncertainty model of Lui & Jarvis (§4.5): the
// first node sits at the origin with heading 0 and variance 0, and every new
// node's variance is the previous node's plus a fixed fraction (6 %) of the
// distance travelled since it. An odometry edge carries the growth over its own
// length, so relaxation (relaxation.h) weighs long links less.
//
// "Variance" here is a radius in metres (see GraphNode::variance), so it can be
// compared with a Euclidean distance without squaring.
//
// All functions are pure and thread-safe.
#ifndef LOOPMAP_CORE_GRAPH_VARIANCE_MODEL_H_
#define LOOPMAP_CORE_GRAPH_VARIANCE_MODEL_H_

#include "absl/status/status.h"

namespace loopmap {

// The first node of every map: origin, heading 0, variance 0 (it is the gauge
// anchor of relaxation).
inline constexpr double kFirstNodeVariance = 0.0;

struct VarianceModelOptions {
  // Default 0.06 (the paper's 6 %). Metres of uncertainty added per metre
  // travelled. Larger values trust odometry less: loop closures then pull the
  // graph harder and the candidate gate (distance < variance) admits more
  // candidates, at the cost of more verification work and more false matches.
  double growth_per_metre = 0.06;
  // Default 1e-3 m. Lower bound of an odometry edge's variance, so that a
  // zero-length step (robot standing still) still yields a finite relaxation
  // weight 1/v. Smaller values let such edges dominate their neighbours.
  double min_edge_variance = 1e-3;

  // INVALID_ARGUMENT unless growth_per_metre >= 0 and min_edge_variance > 0
  // (both finite).
  absl::Status Validate() const;
};

// Variance of a new node, given the previous node's variance and the path
// length travelled since it (the sign of `distance_travelled_m` is ignored).
// Never smaller than `previous_variance`.
double NextNodeVariance(double previous_variance, double distance_travelled_m,
                        const VarianceModelOptions& options);

// Variance of an odometry edge of length |distance_m|: growth * |d|, floored at
// options.min_edge_variance. Always > 0 for valid options.
double OdometryEdgeVariance(double distance_m, const VarianceModelOptions& options);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_GRAPH_VARIANCE_MODEL_H_
