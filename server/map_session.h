// MapSession: the single writer of one map.
//
// Keyframes submitted from any number of streams are queued and processed by
// one writer thread, in submission order: the map's engine (MapEngine, which
// makes every decision) processes each, the session converts its outcomes
// into journal rows and acks, a batch of them is persisted in ONE store
// transaction (group commit), and only then are the acks delivered. A failed commit
// latches the session: every later keyframe is answered UNAVAILABLE until the
// map is reopened, because the in-memory state may be ahead of the disk.
//
// Thread-safety: Submit() and summary() are safe from any thread; callbacks
// run on the writer thread, in submission order, and must not block long.
#ifndef LOOPMAP_SERVER_MAP_SESSION_H_
#define LOOPMAP_SERVER_MAP_SESSION_H_

#include <array>
#include <atomic>
#include <condition_variable>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/container/flat_hash_map.h"
#include "absl/status/statusor.h"
#include "base/clock.h"
#include "base/fault_injection.h"
#include "core/engine/engine_options.h"
#include "core/engine/keyframe_input.h"
#include "core/engine/map_engine.h"
#include "core/engine/map_state.h"
#include "core/graph/node_diff.h"
#include "loopmap/v1/map_service.pb.h"
#include "server/store_history.h"
#include "storage/map_store.h"

namespace loopmap {

struct MapSessionOptions {
  EngineOptions engine;
  // Most keyframes persisted per transaction. Larger batches amortise the
  // fsync (the dominant cost of a durable ack) at the price of ack latency
  // under load; an idle session commits whatever is queued at once.
  int max_batch = 256;

  // Tests' fault seam (base/fault_injection.h): kRestorationComputed is
  // consulted once a restoration's replay is computed, before its commit; an
  // error there fails the restoration like a failed commit. Not owned;
  // nullptr (the default) injects nothing.
  FaultInjector* faults = nullptr;

  absl::Status Validate() const;
};

// What readers may know of a session without touching its state.
struct MapSummary {
  int64_t node_count = 0;
  int64_t head_version = 0;
  int64_t closure_count = 0;
  // Closures by ClosureState (index: its value; 0 unused).
  std::array<int64_t, 6> closures_by_state{};
  int64_t commits = 0;  // Store transactions since the session opened.
  bool latched = false;
};

// What an operator rollback did, or would do (dry run).
struct RollbackReport {
  bool dry_run = false;
  RestorationRecord restoration;  // Revocations, restoration point, new head.
  NodeDiff moved;                 // Head before vs head after.
};

// What an operator approval did, or would do (dry run).
struct ApprovalReport {
  bool dry_run = false;
  ApprovalRecord approval;
  std::string released_robot;  // The robot that was validating the closure, if any.
};

class MapSession {
 public:
  using Done = std::function<void(absl::StatusOr<v1::KeyframeResult>)>;

  // Loads the map's state from the store and starts the writer thread.
  static absl::StatusOr<std::unique_ptr<MapSession>> Open(MapStore* store, const MapRecord& map,
                                                          const MapSessionOptions& options,
                                                          const Clock* clock);
  ~MapSession();  // Close()s.

  MapSession(const MapSession&) = delete;
  MapSession& operator=(const MapSession&) = delete;

  // Queues a prepared keyframe. `input_bytes` is journaled as received.
  // `done` is called exactly once, after the keyframe is durable or refused.
  void Submit(PreparedKeyframe keyframe, std::string input_bytes, Done done);

  MapSummary summary() const;
  const MapRecord& map() const { return map_; }
  // The navigation target the robot's last ack carried; NOT_FOUND for a robot
  // that has sent no keyframe to this map.
  absl::StatusOr<v1::NavigationTarget> navigation(const std::string& robot_id) const;

  // Revokes `closure` (pending or accepted): restores the version before it
  // and replays every later input without it (paper §5.3). With `dry_run`
  // the same work runs on a copy of the map and nothing changes. Runs on the
  // writer, after the keyframes queued before it. NOT_FOUND for an unknown
  // closure; FAILED_PRECONDITION for one that is not pending or accepted.
  absl::StatusOr<RollbackReport> Rollback(ClosureId closure, bool dry_run,
                                          const std::string& operator_id,
                                          const std::string& reason);

  // Accepts the pending `closure` (MapEngine::Approve) and commits the
  // approval; runs on the writer like Rollback. NOT_FOUND for an unknown
  // closure; FAILED_PRECONDITION for one that is not pending.
  absl::StatusOr<ApprovalReport> Approve(ClosureId closure, bool dry_run,
                                         const std::string& operator_id, const std::string& reason);

  // Finishes every queued keyframe (commits included), then stops the writer.
  // Later Submit()s are refused with UNAVAILABLE.
  void Close();

 private:
  struct Item {
    PreparedKeyframe keyframe;
    std::string input_bytes;
    Done done;
    // An operator action to run on the writer instead of a keyframe.
    std::function<void()> action;
  };

  MapSession(MapStore* store, MapRecord map, MapSessionOptions options, const Clock* clock,
             std::unique_ptr<MapEngine> engine);
  void Run();
  void ProcessBatch(std::vector<Item>& items);
  // Commits `batch` (if any); on failure latches the session and answers
  // every result in `depends_on_commit` with the latch.
  void CommitBatch(std::vector<JournaledEdit>& batch,
                   std::vector<absl::StatusOr<v1::KeyframeResult>>& results,
                   std::vector<size_t>& depends_on_commit);
  // Commits a restoration the engine computed (its record, then every
  // replayed step; the trigger's, if any, is last) as one transaction, or
  // latches the session. Returns the trigger's ack.
  absl::StatusOr<std::optional<v1::KeyframeResult>> CommitRestoration(
      const RestorationRecord& record, std::vector<ReplayedStep>& steps, std::string trigger_bytes,
      StoreHistory& history);
  // Latches the session after a restoration that failed half-way or could
  // not be committed; returns the latch.
  absl::Status LatchFailedRestoration(const absl::Status& status);
  absl::StatusOr<RollbackReport> RollbackOnWriter(ClosureId closure, bool dry_run,
                                                  const std::string& operator_id,
                                                  const std::string& reason);
  absl::StatusOr<ApprovalReport> ApproveOnWriter(ClosureId closure, bool dry_run,
                                                 const std::string& operator_id,
                                                 const std::string& reason);
  // Runs `action` on the writer, after the keyframes queued before it, and
  // waits for its answer.
  template <typename T>
  absl::StatusOr<T> RunOnWriter(std::function<absl::StatusOr<T>()> action);
  void PublishSummary();
  // The stored ack for a repeated (robot, seq), or the out-of-order error.
  absl::StatusOr<v1::KeyframeResult> AnswerRepeat(const KeyframeInput& input,
                                                  const std::vector<JournaledEdit>& batch);

  MapStore* const store_;
  const MapRecord map_;
  const MapSessionOptions options_;
  const Clock* const clock_;

  // Owned by the writer thread alone.
  std::unique_ptr<MapEngine> engine_;
  absl::Status latched_;
  absl::flat_hash_map<std::string, v1::NavigationTarget> pending_navigation_;
  // Revocations by an operator, delivered with each robot's next ack.
  absl::flat_hash_map<std::string, v1::Revocation> pending_revocations_;

  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<Item> queue_ ABSL_GUARDED_BY(mu_);
  bool closing_ ABSL_GUARDED_BY(mu_) = false;
  MapSummary summary_ ABSL_GUARDED_BY(mu_);
  std::atomic<int64_t> commits_{0};
  absl::flat_hash_map<std::string, v1::NavigationTarget> navigation_ ABSL_GUARDED_BY(mu_);
  std::thread writer_;
};

}  // namespace loopmap

#endif  // LOOPMAP_SERVER_MAP_SESSION_H_
