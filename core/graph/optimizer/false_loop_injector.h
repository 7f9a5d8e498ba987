// InjectFalseLoops: adds seeded false loop closures to a Se2Problem, so
// robustness can be measured on graphs with known truth (Vertigo's protocol,
// Suenderhauf & Protzel 2012: generateDataset.py).
//
//   kRandom   both ends uniform over the graph (|i - j| > 1).
//   kLocal    j within `local_window` nodes of i.
//   kGrouped  groups of `group_size` consecutive pairs (i + k, j + k), all with
//             the same wrong measurement, as a systematic front-end error.
// Measurements are x, y ~ N(0, sigma_xy), theta ~ N(0, sigma_theta); the
// information is diag(information_diagonal) (Vertigo: 42). Injected edges are
// appended after the original ones, kind kLoop.
//
// Guarantees: deterministic for a seed; the original edges and poses are
// unchanged; `injected` lists the new edges' indices. Thread-safety: pure.
#ifndef LOOPMAP_CORE_GRAPH_OPTIMIZER_FALSE_LOOP_INJECTOR_H_
#define LOOPMAP_CORE_GRAPH_OPTIMIZER_FALSE_LOOP_INJECTOR_H_

#include <cstdint>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "core/graph/optimizer/se2_problem.h"

namespace loopmap {

struct FalseLoopOptions {
  enum class Mode { kRandom = 1, kLocal = 2, kGrouped = 3 };
  Mode mode = Mode::kRandom;  // Default kRandom.
  int count = 100;            // Default 100. Number of false edges to add.
  uint64_t seed = 1;          // Default 1.
  int local_window = 20;      // Default 20 (Vertigo). kLocal only.
  int group_size = 10;        // Default 10. kGrouped only.
  double sigma_xy = 0.3;      // Default 0.3 m (Vertigo).
  double sigma_theta = 10.0 * 3.14159265358979323846 / 180.0;  // Default 10 deg.
  double information_diagonal = 42.0;                          // Default 42 (Vertigo).

  absl::Status Validate() const;
};

// "random", "local", "grouped".
std::string_view FalseLoopModeName(FalseLoopOptions::Mode mode);

struct InjectedProblem {
  Se2Problem problem;
  std::vector<int> injected;  // Indices into problem.edges.
};

// INVALID_ARGUMENT for bad options or a graph with fewer than 4 nodes.
absl::StatusOr<InjectedProblem> InjectFalseLoops(const Se2Problem& problem,
                                                 const FalseLoopOptions& options);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_GRAPH_OPTIMIZER_FALSE_LOOP_INJECTOR_H_
