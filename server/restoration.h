// Restoration (Lui & Jarvis §5.3) as a database rollback plus replay.
//
// Invalidating closure C rewinds the map to C's restoration point (the
// version before it), forces the input that made C to "no loop closure" and
// replays every later input from the journal through the engine, the
// keyframe that triggered the invalidation last. The result is one batch for
// ONE store transaction: its first item abandons every version after the
// restoration point and records the restoration and the revocations; the
// replayed edits follow. A crash before the commit leaves the old map; after
// it, the new one.
//
// Cost: rewinding memory is a copy of the poses at the restoration point;
// the store abandons versions with one UPDATE; replay is the engine's own
// work per input since the point. Nothing grows with the map's history.
//
// Thread-safety: none; the caller is the map's single writer.
#ifndef LOOPMAP_SERVER_RESTORATION_H_
#define LOOPMAP_SERVER_RESTORATION_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/engine/engine_options.h"
#include "core/engine/map_state.h"
#include "loopmap/v1/map_service.pb.h"
#include "server/keyframe_step.h"
#include "storage/map_store.h"

namespace loopmap {

struct RestorationRequest {
  ClosureId closure;
  std::string actor;  // "validator" or "operator:<id>".
  std::string reason;
  // The keyframe whose processing invalidated the closure, if any: replayed
  // last, as a new input.
  const PreparedKeyframe* trigger = nullptr;
  std::string trigger_bytes;
};

struct RestorationContext {
  MapStore* store = nullptr;
  const MapRecord* map = nullptr;
  const EngineOptions* options = nullptr;
  int64_t now_micros = 0;
};

struct RestorationOutcome {
  std::vector<JournaledEdit> batch;  // batch[0]: the restoration record alone.
  RestorationRecord record;
  // Per replayed input, in order (batch[i + 1]); the trigger's is last.
  std::vector<v1::KeyframeResult> results;
  std::optional<v1::KeyframeResult> trigger_result;
};

// `points` must hold the closure's restoration point (see
// LoadRestorationPoint for a closure that is not pending). Rewinds and
// replays into `state`, `points` and `forced`; on error they are unusable
// (the caller latches the map).
absl::StatusOr<RestorationOutcome> RestoreAndReplay(MapState& state, RestorationPoints& points,
                                                    ForcedInputs& forced,
                                                    const RestorationContext& context,
                                                    const RestorationRequest& request);

// The restoration point at `version` read back from the store (O(nodes)):
// for a closure accepted long ago, or a pending one after a restart.
absl::StatusOr<RestorationPoint> LoadRestorationPoint(MapStore& store, const MapRecord& map,
                                                      const MapState& state, VersionId version);

}  // namespace loopmap

#endif  // LOOPMAP_SERVER_RESTORATION_H_
