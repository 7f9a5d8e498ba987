// Inside the keyframe processor: the metric pose of an image closure that
// active validation has just accepted (issue 16 item 4). Not part of the
// engine's API.
//
// Why: a closure with fewer than RankBasedOptions::metric_min_inliers
// verified inliers is detected position-only ("the robot is near the matched
// node", sigma closure_position_sigma_m) and held pending, because a
// look-alike's metric pose with its centimetre sigma would pull the map into
// agreement before validation judged it. Once validation has accepted it,
// that caution has done its work, while the position-only pose is off by the
// true offset of the two keyframes (up to 1.6 m in make demo's run), which
// the metric closures around it then fight. So the validator registers the
// closure's two panoramas again and adds their metric relative pose to the
// graph as a loop edge of the validating input (the graph stays append-only,
// so versions, restoration and replay need nothing new); the closure's record
// keeps the pose it was detected with, and its reason says what was added.
#ifndef LOOPMAP_CORE_ENGINE_CLOSURE_REREGISTRATION_H_
#define LOOPMAP_CORE_ENGINE_CLOSURE_REREGISTRATION_H_

#include <optional>
#include <string>

#include "core/engine/engine_options.h"
#include "core/engine/map_state.h"
#include "core/graph/pose_graph.h"
#include "core/map_edit.h"

namespace loopmap::engine_internal {

struct Reregistration {
  GraphEdge edge;      // matched -> query, the metric T_matched_query.
  std::string detail;  // For the closure's reason: the pose and its inliers.
};

// The metric loop edge for `closure`, or nullopt with the reason in
// `why_not` ("" when re-registration does not apply: a closure that is not
// a position-only image closure, or metric poses switched off).
std::optional<Reregistration> ReregisterValidatedClosure(const MapState& state,
                                                         const ClosureRecord& closure,
                                                         const EngineOptions& options,
                                                         std::string& why_not);

}  // namespace loopmap::engine_internal

#endif  // LOOPMAP_CORE_ENGINE_CLOSURE_REREGISTRATION_H_
