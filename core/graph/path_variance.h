// Node variances from the graph's structure: each node's positional variance
// is the smallest sum of edge variances over any path from an anchor (a node
// no odometry edge leads into: a robot's first node, variance 0).
//
// Why not relaxation's own variance update: iterating Duckett's harmonic-mean
// rule re-uses the same information every sweep, and on a chain its fixed
// point grows with the SQUARE of the distance from the anchor (measured: 33 m
// "variance" after 86 m driven at 6 %/m). The path rule keeps the paper's
// node model exactly on a chain (previous + 6 % of the distance), and after a
// closure a node near the revisited place inherits that place's variance plus
// the closure's, which is what the variance gate needs.
// Pure; O(E log V).
#ifndef LOOPMAP_CORE_GRAPH_PATH_VARIANCE_H_
#define LOOPMAP_CORE_GRAPH_PATH_VARIANCE_H_

#include "core/graph/pose_graph.h"

namespace loopmap {

void AssignPathVariances(PoseGraph& graph);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_GRAPH_PATH_VARIANCE_H_
