// ApplyComputedKeyframe: what the map's writer does with one computed
// keyframe, in ingest and in a replay alike: take a restoration point when
// the keyframe makes a closure pending (the state before it, paper §5.3),
// apply the edit, drop the point of a closure it validated, run the planner,
// and say what happened (KeyframeOutcome), which the server turns into the
// ack and the journal row.
//
// Thread-safety: none; the caller is the map's single writer.
#ifndef LOOPMAP_CORE_ENGINE_KEYFRAME_STEP_H_
#define LOOPMAP_CORE_ENGINE_KEYFRAME_STEP_H_

#include <cstdint>
#include <optional>
#include <string>
#include <utility>

#include "absl/container/flat_hash_map.h"
#include "core/engine/engine_options.h"
#include "core/engine/keyframe_processor.h"
#include "core/engine/map_state.h"
#include "core/map_edit.h"
#include "core/planning/loop_closing_planner.h"

namespace loopmap {

// The restoration points of the map's pending closures.
using RestorationPoints = absl::flat_hash_map<ClosureId, RestorationPoint>;

// What one applied input did: its edit (node, edges, closure, closure
// changes, pose updates, audit, version), the pose and variance its node has
// after the step's correction, and the planner's next step for its robot.
struct KeyframeOutcome {
  KeyframeEdit edit;
  Pose2 T_world_node;
  double variance = 0.0;
  PlannerDecision navigation;
};

// `computed` must not carry an invalidation (the caller restores instead).
// `decide_navigation`: see PlannerInput::decide.
KeyframeOutcome ApplyComputedKeyframe(MapState& state, ComputedEdit& computed,
                                      PreparedKeyframe& keyframe, const EngineOptions& options,
                                      RestorationPoints& points, bool decide_navigation = true);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_ENGINE_KEYFRAME_STEP_H_
