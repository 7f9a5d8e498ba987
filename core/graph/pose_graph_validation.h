// ValidatePoseGraph: the structural invariants every PoseGraph consumer
// (relaxation, storage, the server) relies on, checked in one place. Call it on
// graphs that come from outside the process (a decoded row, a request); graphs
// built by core/ code satisfy it by construction.
//
// Pure and thread-safe.
#ifndef LOOPMAP_CORE_GRAPH_POSE_GRAPH_VALIDATION_H_
#define LOOPMAP_CORE_GRAPH_POSE_GRAPH_VALIDATION_H_

#include "absl/status/status.h"
#include "core/graph/pose_graph.h"

namespace loopmap {

// OK iff: nodes[i].id == NodeId(i); every pose is finite; every node variance
// is finite and >= 0; every edge joins two distinct existing nodes, has a finite
// measurement, a finite variance >= 0 and a finite theta_sigma >= 0.
// Otherwise INVALID_ARGUMENT naming the first offending node or edge index.
absl::Status ValidatePoseGraph(const PoseGraph& graph);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_GRAPH_POSE_GRAPH_VALIDATION_H_
