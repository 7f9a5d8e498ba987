// ComputeKeyframeEdit: the engine's write path for one keyframe, a pure
// function of (map state, prepared keyframe, options, time).
//
//  1. node model (paper §4.5): a robot's first node at the origin, heading 0,
//     variance 0; then the odometry motion composed onto the previous node's
//     estimate, variance + 6 % of the distance travelled;
//  2. loop-closure detection (rank-based framework, §5.1);
//  3. on an accepted closure: the robot pose corrected to the constraint and
//     global relaxation (Duckett, 20 iterations); the corrected poses are the
//     edit's pose updates.
// The result is an edit to persist, never a mutation.
#ifndef LOOPMAP_CORE_ENGINE_KEYFRAME_PROCESSOR_H_
#define LOOPMAP_CORE_ENGINE_KEYFRAME_PROCESSOR_H_

#include <cstdint>

#include "absl/status/statusor.h"
#include "core/engine/engine_options.h"
#include "core/engine/keyframe_input.h"
#include "core/engine/map_state.h"
#include "core/map_edit.h"

namespace loopmap {

struct ComputedEdit {
  KeyframeEdit edit;
  // The keyframe's signature, for MapState::Apply (it is also encoded in the
  // edit's descriptors, for storage).
  std::optional<HaarSignature> signature;
};

// What MapState::Apply needs of a computed keyframe, moved out of it.
NodeDescriptors TakeDescriptors(ComputedEdit& computed, PreparedKeyframe& keyframe);

// INVALID_ARGUMENT for a sequence number at or below the robot's last one
// (the caller answers duplicates before calling) or an impossible jump.
absl::StatusOr<ComputedEdit> ComputeKeyframeEdit(const MapState& state,
                                                 const PreparedKeyframe& keyframe,
                                                 const EngineOptions& options,
                                                 int64_t now_micros);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_ENGINE_KEYFRAME_PROCESSOR_H_
