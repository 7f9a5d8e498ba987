// Initial guesses for a Se2Problem (ALGORITHMS.md §7: initialisation decides
// whether a local solver reaches the optimum).
//
//   kFromProblem   keep problem.poses as given (e.g. the file's vertices).
//   kOdometry      chain odometry edges (to == from + 1) from node 0; nodes the
//                  chain does not reach fall back to the spanning tree.
//   kSpanningTree  breadth-first over ALL edges (odometry and loops, either
//                  direction) from node 0, composing the measurements along the
//                  BFS tree. Short paths through loop closures carry far less
//                  drift than long odometry chains; on graphs where the file's
//                  guess and chained odometry both stall a local solver (e.g.
//                  manhattan, ~20x the optimum), this one reaches it.
//
// Guarantees: node 0 (or the first fixed node) keeps its pose; every node gets
// a finite pose; nodes in components unreachable from the root keep their
// given pose. Deterministic (neighbours visited in edge order). O(N + E).
// Thread-safety: pure functions.
#ifndef LOOPMAP_CORE_GRAPH_OPTIMIZER_SE2_INITIALIZATION_H_
#define LOOPMAP_CORE_GRAPH_OPTIMIZER_SE2_INITIALIZATION_H_

#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "core/graph/optimizer/se2_problem.h"
#include "core/types.h"

namespace loopmap {

enum class Se2Initialization { kFromProblem = 0, kOdometry = 1, kSpanningTree = 2 };

// "file" (kFromProblem), "odometry", "tree"; INVALID_ARGUMENT otherwise.
absl::StatusOr<Se2Initialization> ParseSe2Initialization(std::string_view name);
std::string_view Se2InitializationName(Se2Initialization init);

// Poses for `problem` under `init`. The problem must be valid.
std::vector<Pose2> InitialSe2Poses(const Se2Problem& problem, Se2Initialization init);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_GRAPH_OPTIMIZER_SE2_INITIALIZATION_H_
