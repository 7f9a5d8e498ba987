// ComputeKeyframeEdit: the engine's write path for one keyframe, a pure
// function of (map state, prepared keyframe, options, time).
//
//  1. node model (paper §4.5): a robot's first node at the origin, heading 0,
//     variance 0; then the odometry motion composed onto the previous node's
//     estimate, variance + 6 % of the distance travelled;
//  2. loop-closure detection (rank-based framework, §5.1);
//  3. on an accepted closure: the robot pose corrected to the constraint and
//     the graph corrected by EngineOptions::backend (warm Ceres least squares
//     by default, the incremental smoother, or Duckett's relaxation); the
//     corrected poses are the edit's pose updates.
// The result is an edit to persist, never a mutation of the map. One cache
// is: with GraphBackend::kIncremental the map's smoother
// (MapState::incremental_backend) moves on to the edit's graph, and rebuilds
// itself if the edit is then not applied (incremental_backend.h).
#ifndef LOOPMAP_CORE_ENGINE_KEYFRAME_PROCESSOR_H_
#define LOOPMAP_CORE_ENGINE_KEYFRAME_PROCESSOR_H_

#include <cstdint>
#include <optional>
#include <string>

#include "absl/status/statusor.h"
#include "core/engine/engine_options.h"
#include "core/engine/input_directives.h"
#include "core/engine/keyframe_input.h"
#include "core/engine/map_state.h"
#include "core/map_edit.h"

namespace loopmap {

// A pending closure the keyframe contradicted (paper §5.2, case 2 or 3).
struct Invalidation {
  ClosureId closure;
  std::string reason;
};

struct ComputedEdit {
  KeyframeEdit edit;
  // The keyframe's signature, for MapState::Apply (it is also encoded in the
  // edit's descriptors, for storage).
  std::optional<HaarSignature> signature;
  // The robot's validation after this keyframe: set while a closure of its
  // is pending (a new pending closure starts one).
  std::optional<PendingValidation> validation;
  // Set when the keyframe invalidated the robot's pending closure: the edit
  // must NOT be applied; the caller restores the closure's restoration point
  // and replays the later inputs, this one included (paper §5.3).
  std::optional<Invalidation> invalidation;
  // The robot's Bayes filter after this keyframe (LoopFramework::kBayes).
  std::optional<BayesLoopFilter> belief;
};

// What MapState::Apply needs of a computed keyframe, moved out of it.
NodeDescriptors TakeDescriptors(ComputedEdit& computed, PreparedKeyframe& keyframe);

// INVALID_ARGUMENT for a sequence number at or below the robot's last one
// (the caller answers duplicates before calling) or an impossible jump.
// `directive` is what was decided about this input before (a replay):
// with no_closure (its closure was invalidated) detection runs for the audit
// but closes nothing, the reason recorded; with an approval, a closure to the
// approved matched node that would be held pending is accepted at once, the
// approval recorded as its transition.
absl::StatusOr<ComputedEdit> ComputeKeyframeEdit(const MapState& state,
                                                 const PreparedKeyframe& keyframe,
                                                 const EngineOptions& options, int64_t now_micros,
                                                 const InputDirective& directive = {});

}  // namespace loopmap

#endif  // LOOPMAP_CORE_ENGINE_KEYFRAME_PROCESSOR_H_
