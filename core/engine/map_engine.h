// MapEngine: the engine of one map, the only thing that decides what an input
// does to it. It owns the map's in-memory state, the restoration points of
// its pending closures and the inputs restorations forced to "no loop
// closure", and has one entry point per kind of write:
//
//   Process   one new keyframe (already prepared: PrepareKeyframe is pure and
//             the server runs it on the receiving thread, so streams extract
//             features in parallel): compute its edit, apply it, plan the
//             robot's next step, or, when it invalidates a pending closure,
//             restore that closure (rewind + replay, the keyframe last);
//   Rollback  an operator's revocation of a pending or accepted closure, or
//             its dry run on a copy of the map;
//   Approve   an operator's acceptance of a pending closure: the robot stops
//             validating it, and every later replay keeps it.
//
// Each returns what changed, for the caller to persist in ONE transaction and
// convert for the wire; nothing here touches a store or a message. The past
// that memory does not hold (journaled inputs, older versions) is read
// through MapHistory.
//
// Memory runs ahead of the store: an outcome is applied before the caller
// commits it (so the next keyframe of a batch sees it). A failed commit
// leaves the engine ahead of the disk; the caller must then stop writing
// (the server latches the map until it is reopened).
//
// Thread-safety: none; the map's single writer owns it.
#ifndef LOOPMAP_CORE_ENGINE_MAP_ENGINE_H_
#define LOOPMAP_CORE_ENGINE_MAP_ENGINE_H_

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/engine/engine_options.h"
#include "core/engine/keyframe_processor.h"
#include "core/engine/keyframe_step.h"
#include "core/engine/map_state.h"
#include "core/engine/restoration.h"
#include "core/graph/node_diff.h"

namespace loopmap {

// What one new input did.
struct InputOutcome {
  // Set when the input invalidated a pending closure: persist it with
  // `steps` as one transaction (the restoration first).
  std::optional<RestorationRecord> restoration;
  // In processing order; the input's own step is last. Without a
  // restoration it is the only one.
  std::vector<ReplayedStep> steps;
};

// What an operator rollback did, or would do (dry run).
struct RollbackOutcome {
  RestorationOutcome restoration;
  NodeDiff moved;  // Head before vs head after.
};

// What an operator approval did: one version (no node, no pose moves) that
// accepts the closure, to persist with the approval record.
struct ApprovalOutcome {
  ApprovalRecord record;
  KeyframeEdit edit;           // version and closure_changes only.
  std::string released_robot;  // The robot that was validating it ("" if none).
};

class MapEngine {
 public:
  MapEngine(std::unique_ptr<MapState> state, const EngineOptions& options,
            RestorationPoints points = {}, InputDirectives directives = {});

  const MapState& state() const { return *state_; }
  const EngineOptions& options() const { return options_; }
  // False once a restoration failed half-way: memory is neither the old map
  // nor the restored one, and nothing more may be written.
  bool usable() const { return usable_; }

  // One new input: its robot's seq must be above the robot's last (the
  // caller answers repeats from the journal). An input the engine refuses
  // (INVALID_ARGUMENT, or a decision that could not be computed) changes
  // nothing; a failed restoration leaves the engine !usable().
  absl::StatusOr<InputOutcome> Process(PreparedKeyframe& keyframe, int64_t now_micros,
                                       MapHistory& history);

  // Revokes `closure` (pending or accepted): restores the version before it
  // and replays every later input without it (paper §5.3). `actor` is
  // "operator:<id>". NOT_FOUND for an unknown closure; FAILED_PRECONDITION
  // for one that is not pending or accepted, or that the map's first version
  // made. With `dry_run` the same work runs on a copy and nothing changes.
  absl::StatusOr<RollbackOutcome> Rollback(ClosureId closure, const std::string& actor,
                                           const std::string& reason, bool dry_run,
                                           int64_t now_micros, MapHistory& history);

  // Accepts the pending `closure` for `actor` ("operator:<id>"), with
  // `reason`. NOT_FOUND for an unknown closure; FAILED_PRECONDITION for one
  // that is not pending (an accepted one needs nothing; a revoked one is
  // gone: its input would have to be replayed). With `dry_run` nothing
  // changes.
  absl::StatusOr<ApprovalOutcome> Approve(ClosureId closure, const std::string& actor,
                                          const std::string& reason, bool dry_run,
                                          int64_t now_micros);

 private:
  // The closure an operator decides on: FAILED_PRECONDITION once the engine
  // is unusable, NOT_FOUND for an unknown closure.
  absl::StatusOr<const ClosureRecord*> DecidableClosure(ClosureId closure) const;
  absl::StatusOr<RestorationOutcome> Restore(ClosureId closure, const std::string& actor,
                                             const std::string& reason,
                                             const PreparedKeyframe* trigger, int64_t now_micros,
                                             MapHistory& history);

  std::unique_ptr<MapState> state_;
  EngineOptions options_;
  RestorationPoints points_;
  InputDirectives directives_;
  bool usable_ = true;
};

}  // namespace loopmap

#endif  // LOOPMAP_CORE_ENGINE_MAP_ENGINE_H_
