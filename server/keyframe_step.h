// ApplyComputedKeyframe: what the map's writer does with one computed
// keyframe, in ingest and in a replay alike: take a restoration point when
// the keyframe makes a closure pending (the state before it, paper §5.3),
// apply the edit, drop the point of a closure it validated, run the planner
// and build the ack.
//
// Thread-safety: none; the caller is the map's single writer.
#ifndef LOOPMAP_SERVER_KEYFRAME_STEP_H_
#define LOOPMAP_SERVER_KEYFRAME_STEP_H_

#include <string>

#include "absl/container/flat_hash_map.h"
#include "core/engine/engine_options.h"
#include "core/engine/keyframe_processor.h"
#include "core/engine/map_state.h"
#include "loopmap/v1/map_service.pb.h"

namespace loopmap {

// The restoration points of the map's pending closures.
using RestorationPoints = absl::flat_hash_map<ClosureId, RestorationPoint>;

// Inputs forced to "no loop closure" by restorations, with the reason.
class ForcedInputs {
 public:
  void Insert(const std::string& robot_id, int64_t seq, std::string reason);
  std::optional<std::string> Find(const std::string& robot_id, int64_t seq) const;

 private:
  absl::flat_hash_map<std::pair<std::string, int64_t>, std::string> reasons_;
};

// `computed` must not carry an invalidation (the caller restores instead).
// `decide_navigation`: see PlannerInput::decide.
v1::KeyframeResult ApplyComputedKeyframe(MapState& state, ComputedEdit& computed,
                                         PreparedKeyframe& keyframe, const EngineOptions& options,
                                         RestorationPoints& points, bool decide_navigation = true);

}  // namespace loopmap

#endif  // LOOPMAP_SERVER_KEYFRAME_STEP_H_
