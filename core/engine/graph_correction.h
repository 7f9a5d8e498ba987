// Inside the keyframe processor: correcting the map's graph after a closure
// by EngineOptions::backend (warm Ceres least squares, the incremental
// smoother of incremental_backend.h, or Duckett's relaxation), shared by the
// normal path and active validation through CommitClosure. Not part of the
// engine's API.
#ifndef LOOPMAP_CORE_ENGINE_GRAPH_CORRECTION_H_
#define LOOPMAP_CORE_ENGINE_GRAPH_CORRECTION_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/engine/engine_options.h"
#include "core/engine/map_state.h"
#include "core/map_edit.h"

namespace loopmap::engine_internal {

struct GraphCorrection {
  // Every node whose estimate or variance changed (by more than 1e-9), the
  // edit's new node included.
  std::vector<PoseUpdate> updates;
  int iterations = 0;
  double max_correction_m = 0.0;
  std::string backend;  // What solved it, with its numbers, for the audit.
  // e^T Omega e of each new loop edge at the solution (g2o's convention):
  // the closure's, then the additional loops'.
  std::vector<double> loop_chi2;
};

// The graph with the edit's node (at edit.node.T_world_node) and edges added,
// corrected; INTERNAL when the solver breaks down.
absl::StatusOr<GraphCorrection> CorrectGraph(const MapState& state, const KeyframeEdit& edit,
                                             const EngineOptions& options);

// The last CorrectGraph's result will not be applied (the closure was
// quarantined): the incremental smoother, which holds its edges, is dropped.
void DiscardCorrection(const MapState& state, const EngineOptions& options);

// Whether the last correction stopped at its work bounds with work left
// (the incremental backend's settling, IncrementalBackendOptions::
// resume_settling) on the graph `state` still has, so that a keyframe
// without a closure should correct the graph too (CorrectGraph of its edit
// goes on where the last one stopped).
bool CorrectionInterrupted(const MapState& state, const EngineOptions& options);

}  // namespace loopmap::engine_internal

#endif  // LOOPMAP_CORE_ENGINE_GRAPH_CORRECTION_H_
