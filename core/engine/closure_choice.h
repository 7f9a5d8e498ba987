// Inside the keyframe processor: finding the closure for a keyframe and
// committing it, shared by the normal path (keyframe_processor.cc) and active
// validation (active_validation.cc). Not part of the engine's API.
#ifndef LOOPMAP_CORE_ENGINE_CLOSURE_CHOICE_H_
#define LOOPMAP_CORE_ENGINE_CLOSURE_CHOICE_H_

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/appearance/haar_signature.h"
#include "core/detection/bayes_loop_filter.h"
#include "core/detection/rank_based_detector.h"
#include "core/engine/engine_options.h"
#include "core/engine/keyframe_processor.h"
#include "core/engine/map_state.h"

namespace loopmap::engine_internal {

// What closes a keyframe, and how much the constraint is trusted.
struct ClosureChoice {
  AcceptedCandidate accepted;
  ClosureDetector detector = ClosureDetector::kRankBased;
  std::string reason;
  double loop_variance = 0.0;
  // The loop edge's information when its source stated a covariance (a
  // robot's proposal; GraphEdge::information), else its sigmas are.
  std::optional<std::array<double, 6>> loop_information;
  // Further robot proposals the keyframe closes too (KeyframeEdit::
  // additional_loops); their own `additional` is empty.
  std::vector<ClosureChoice> additional;
};

// The map's own detector for the keyframe's sensor (camera, panorama, then
// laser), then the robot's proposals; every candidate lands in edit.audit.
// With the Bayes framework `belief` receives the stepped filter. NOT_FOUND
// when a proposal names a node the map does not have.
absl::StatusOr<std::optional<ClosureChoice>> FindClosure(
    const MapState& state, const PreparedKeyframe& keyframe,
    const std::optional<HaarSignature>& signature, const EngineOptions& options, KeyframeEdit& edit,
    std::optional<BayesLoopFilter>& belief);

// Records the closure and its loop edge (and the choice's additional ones,
// when the closure is accepted rather than pending), moves the robot by the
// constraint and corrects the whole graph; the corrected poses are the edit's
// updates. When the solved graph cannot agree with one of the loops, the
// closure is quarantined (rejected) instead, the additional ones dropped, and
// the edit keeps the odometry pose.
absl::Status CommitClosure(const MapState& state, const ClosureChoice& choice,
                           ClosureState closure_state, const EngineOptions& options,
                           KeyframeEdit& edit);

}  // namespace loopmap::engine_internal

#endif  // LOOPMAP_CORE_ENGINE_CLOSURE_CHOICE_H_
