// MemoryMapStore: an in-memory MapStore with the same semantics as
// SqliteMapStore (same ids, orders, visibility rules and error codes; the
// contract test runs against both), for tests of the server.
//
// It can be told to fail commits (FailCommitAfter) so tests can check that the
// server latches a map read-only after a failed commit (a failed batch,
// restorations included, leaves nothing visible), and to mark versions
// abandoned directly (MarkAbandoned).
//
// Nothing is durable. Thread-safety: every method takes one mutex; safe to call
// from any thread.
#ifndef LOOPMAP_STORAGE_MEMORY_MEMORY_MAP_STORE_H_
#define LOOPMAP_STORAGE_MEMORY_MEMORY_MAP_STORE_H_

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/synchronization/mutex.h"
#include "base/clock.h"
#include "storage/map_store.h"

namespace loopmap {

class MemoryMapStore final : public MapStore {
 public:
  // `clock` stamps MapRecord::created_micros; not owned, nullptr means the
  // system clock.
  explicit MemoryMapStore(const Clock* clock = nullptr);
  ~MemoryMapStore() override;

  absl::StatusOr<MapRecord> CreateMap(const std::string& name, const std::string& options) override;
  absl::StatusOr<std::vector<MapRecord>> ListMaps() override;
  absl::Status DeleteMap(MapId map) override;
  absl::StatusOr<MapRecord> GetMap(const std::string& name) override;
  absl::Status Commit(MapId map, std::span<const JournaledEdit> batch) override;
  absl::StatusOr<LoadedMap> LoadMap(MapId map) override;
  absl::StatusOr<std::optional<JournalEntry>> FindJournal(MapId map, const std::string& robot_id,
                                                          int64_t seq) override;
  absl::StatusOr<GraphPage> ReadGraph(MapId map, const GraphPageRequest& request) override;
  absl::StatusOr<std::vector<VersionRecord>> ListVersions(MapId map) override;
  absl::StatusOr<std::vector<ClosureRecord>> ListClosures(MapId map) override;
  absl::StatusOr<ClosureDetail> GetClosure(MapId map, ClosureId id) override;
  absl::StatusOr<std::vector<RestorationRecord>> ListRestorations(MapId map) override;
  absl::StatusOr<std::vector<ApprovalRecord>> ListApprovals(MapId map) override;

  // Fault injection: the next `n` Commit() calls that would succeed do; the one
  // after fails with `status` and stores nothing. With `sticky`, every later
  // commit fails too (a dead disk) until ClearCommitFailure().
  void FailCommitAfter(int n,
                       absl::Status status = absl::UnavailableError("injected commit failure"),
                       bool sticky = false);
  void ClearCommitFailure();
  // Commits that succeeded so far (empty batches included).
  int successful_commits() const;

  // Marks `version` abandoned with `reason` without a restoration record (for
  // tests; Commit() with a JournaledEdit::restoration is the real path).
  // NOT_FOUND for an unknown map or version.
  absl::Status MarkAbandoned(MapId map, VersionId version, const std::string& reason);

  // Every closure state change recorded, oldest first (the store keeps them like
  // SQLite's closure_transitions table).
  struct Transition {
    ClosureId closure;
    std::optional<ClosureState> from;  // nullopt at creation.
    ClosureState to;
    VersionId version;
    std::string actor;
    std::string reason;
    int64_t at_micros = 0;
  };
  absl::StatusOr<std::vector<Transition>> ClosureTransitions(MapId map, ClosureId id);

 private:
  struct MapData;
  struct FailurePlan {
    int remaining_successes = 0;
    absl::Status status;
    bool sticky = false;
  };

  MapData* FindLocked(MapId map) ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  absl::Status ConflictsLocked(const MapData& data, std::span<const JournaledEdit> batch) const
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  void ApplyLocked(MapData& data, std::span<const JournaledEdit> batch)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);

  const Clock* clock_;
  std::unique_ptr<Clock> owned_clock_;
  mutable absl::Mutex mu_;
  std::vector<std::unique_ptr<MapData>> maps_ ABSL_GUARDED_BY(mu_);  // maps_[i] has id i + 1.
  std::optional<FailurePlan> failure_ ABSL_GUARDED_BY(mu_);
  int successful_commits_ ABSL_GUARDED_BY(mu_) = 0;
};

}  // namespace loopmap

#endif  // LOOPMAP_STORAGE_MEMORY_MEMORY_MAP_STORE_H_
