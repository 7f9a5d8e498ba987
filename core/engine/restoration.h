// Restoration (Lui & Jarvis §5.3) as a database rollback plus replay.
//
// Invalidating closure C rewinds the map to C's restoration point (the
// version before it), forces the input that made C to "no loop closure" and
// replays every later input through the engine, the keyframe that triggered
// the invalidation last. The inputs come from the map's history (the store's
// journal, through MapHistory); the outcome is everything ONE store
// transaction must write: the restoration record (every version after the
// restoration point abandoned, the revocations) and each replayed step. A
// crash before that commit leaves the old map; after it, the new one.
//
// Cost: rewinding memory is a copy of the poses at the restoration point;
// the store abandons versions with one UPDATE; replay is the engine's own
// work per input since the point. Nothing grows with the map's history.
//
// Thread-safety: none; the caller is the map's single writer.
#ifndef LOOPMAP_CORE_ENGINE_RESTORATION_H_
#define LOOPMAP_CORE_ENGINE_RESTORATION_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/engine/engine_options.h"
#include "core/engine/keyframe_step.h"
#include "core/engine/map_state.h"
#include "core/map_edit.h"
#include "core/planning/loop_closing_planner.h"

namespace loopmap {

// What a restoration reads of the map's past that memory no longer holds.
class MapHistory {
 public:
  virtual ~MapHistory() = default;
  // The input `node` was made from, prepared again. DATA_LOSS when it is
  // missing or does not decode.
  virtual absl::StatusOr<PreparedKeyframe> JournaledInput(const NodeRecord& node) = 0;
  // Every node as it was at `version`, in id order; `edge_count` is how many
  // edges that version had.
  virtual absl::StatusOr<std::vector<NodeRecord>> NodesAt(VersionId version,
                                                          size_t* edge_count) = 0;
  // The planner state robot `robot_id` carried after its keyframe `seq`.
  virtual absl::StatusOr<PlannerState> PlannerAfter(const std::string& robot_id, int64_t seq) = 0;
  // The version `version` was made on. NOT_FOUND for an unknown version; an
  // invalid id for the map's first.
  virtual absl::StatusOr<VersionId> ParentOf(VersionId version) = 0;
};

struct RestorationRequest {
  ClosureId closure;
  std::string actor;  // "validator" or "operator:<id>".
  std::string reason;
  // The keyframe whose processing invalidated the closure, if any: replayed
  // last, as a new input.
  const PreparedKeyframe* trigger = nullptr;
};

// One input replayed by a restoration, in processing order.
struct ReplayedStep {
  std::string robot_id;
  int64_t seq = 0;
  double stamp = 0.0;
  // The request's trigger (a new input, journaled now) rather than an input
  // already in the journal.
  bool trigger = false;
  KeyframeOutcome outcome;
};

struct RestorationOutcome {
  RestorationRecord record;
  std::vector<ReplayedStep> steps;  // The trigger's, if any, is last.
};

// `points` must hold the closure's restoration point (see
// LoadRestorationPoint for a closure that is not pending). Rewinds and
// replays into `state`, `points` and `directives`; on error they are unusable
// (the caller latches the map).
absl::StatusOr<RestorationOutcome> RestoreAndReplay(
    MapState& state, RestorationPoints& points, InputDirectives& directives, MapHistory& history,
    const EngineOptions& options, int64_t now_micros, const RestorationRequest& request);

// The restoration point at `version` read back from the history (O(nodes)):
// for a closure accepted long ago, or a pending one after a restart.
absl::StatusOr<RestorationPoint> LoadRestorationPoint(MapHistory& history, const MapState& state,
                                                      VersionId version);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_ENGINE_RESTORATION_H_
