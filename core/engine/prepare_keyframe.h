// PrepareKeyframe: validates a keyframe and computes everything that depends
// on the keyframe alone (image decode, features). The Haar signature depends
// on the estimated heading and is computed by ComputeKeyframeEdit.
//
// Bad input is INVALID_ARGUMENT naming the keyframe and the field, e.g.
//   keyframe 42 of robot "r1": odometry.theta is NaN
// Pure and thread-safe.
#ifndef LOOPMAP_CORE_ENGINE_PREPARE_KEYFRAME_H_
#define LOOPMAP_CORE_ENGINE_PREPARE_KEYFRAME_H_

#include "absl/status/statusor.h"
#include "core/engine/engine_options.h"
#include "core/engine/keyframe_input.h"

namespace loopmap {

absl::StatusOr<PreparedKeyframe> PrepareKeyframe(KeyframeInput input,
                                                 const EngineOptions& options);

// Only the checks, without decoding: what a request validator needs.
absl::Status ValidateKeyframeInput(const KeyframeInput& input, const EngineOptions& options);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_ENGINE_PREPARE_KEYFRAME_H_
