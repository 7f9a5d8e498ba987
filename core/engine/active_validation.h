// Active validation (paper §5.2) inside the keyframe processor: whether a
// new closure is doubtful enough to be held pending, and how each later
// keyframe of the robot judges a pending one. Not part of the engine's API.
#ifndef LOOPMAP_CORE_ENGINE_ACTIVE_VALIDATION_H_
#define LOOPMAP_CORE_ENGINE_ACTIVE_VALIDATION_H_

#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "core/engine/closure_choice.h"

namespace loopmap::engine_internal {

// Why a closure needs validation, or nullopt when it does not.
// `estimate` is the robot's pose before the closure.
std::optional<std::string> Doubt(const MapState& state, const ClosureChoice& choice,
                                 const std::vector<CandidateAudit>& audit, const Pose2& estimate,
                                 const ValidationOptions& options);

// One keyframe of a robot whose closure is pending: the strongest confident
// match (>= validating_min_inliers) within 1.25 n x of the matched node, or
// within expected_radius_m of where the closure puts the robot, validates,
// unless it lies nearer (by absence_margin_m) where odometry alone puts the
// robot; one elsewhere invalidates, and so does none for max_attempts
// keyframes.
// The outcome lands in `computed` (closure_changes, invalidation, or the
// pending state carried on).
absl::Status ValidateStep(const MapState& state, const PreparedKeyframe& keyframe,
                          const EngineOptions& options, PendingValidation pending,
                          ComputedEdit& computed);

}  // namespace loopmap::engine_internal

#endif  // LOOPMAP_CORE_ENGINE_ACTIVE_VALIDATION_H_
