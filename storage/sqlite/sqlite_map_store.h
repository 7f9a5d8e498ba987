// SqliteMapStore: the embedded MapStore, one SQLite file in WAL mode.
//
// Durability: with the default synchronous=FULL every OK Commit() has been
// fsync-ed to the WAL, so it survives kill -9 and power loss. Commit() runs the
// whole batch in one BEGIN IMMEDIATE transaction with cached prepared
// statements (group commit: a session batches up to max_batch inputs); on any
// error it rolls back, so nothing of the batch is visible, and returns
// UNAVAILABLE (I/O, disk full, busy), INTERNAL (a constraint failed: a bug in
// the caller, e.g. a duplicate journal key) or INVALID_ARGUMENT (a misshapen
// batch, see storage/internal/batch_check.h), naming the map and the input.
//
// Versions: rows are stamped with the version that wrote them; reading version
// V shows rows with version <= V whose version is not abandoned (a reader of an
// abandoned V also sees abandoned rows up to V; that may include rows of older
// abandoned branches). A node's pose at V is its latest such node_poses row.
// The head is the highest non-abandoned version. See migrations/0001_initial.sql.
//
// Restorations (migrations/0002_restorations.sql): a batch item's restoration
// is applied before its journal row and edit, in the batch's transaction; see
// sqlite_edit_writer.h for the rows it writes.
//
// Schema: migrations compiled into the binary are applied at Open(); a database
// from a newer loopmapd is refused with FAILED_PRECONDITION.
//
// Thread-safety: all methods may be called concurrently. Writes (CreateMap,
// Commit) use the writer connection under writer_mu_. For a file database,
// reads use a second, read-only connection under reader_mu_, so reads never
// wait for a commit's fsync (WAL snapshot isolation; each read method runs in
// one read transaction, so it sees one consistent version of the data). For
// ":memory:" both go through the writer connection.
#ifndef LOOPMAP_STORAGE_SQLITE_SQLITE_MAP_STORE_H_
#define LOOPMAP_STORAGE_SQLITE_SQLITE_MAP_STORE_H_

#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/synchronization/mutex.h"
#include "base/clock.h"
#include "base/fault_injection.h"
#include "storage/map_store.h"

namespace loopmap {

namespace sqlite_internal {
class Connection;
}  // namespace sqlite_internal

struct SqliteOptions {
  enum class Synchronous {
    // fsync on every commit: an acked commit survives power loss. Default.
    kFull,
    // No fsync per commit in WAL mode: survives kill -9 but the last commits
    // may be lost on power loss; several times the commit rate on slow disks.
    kNormal,
  };
  Synchronous synchronous = Synchronous::kFull;

  // How long a statement waits for another process's lock before failing with
  // UNAVAILABLE. Default 5 s; must be >= 0.
  int busy_timeout_ms = 5000;

  // Reads on their own read-only connection (file databases only), so they run
  // beside a commit. Default true; false funnels everything through one
  // connection and one mutex.
  bool separate_read_connection = true;

  // Time source for MapRecord::created_micros. Not owned; nullptr means the
  // system clock. Must outlive the store.
  const Clock* clock = nullptr;

  // Tests' fault seam (base/fault_injection.h): kBeforeCommit fails a commit
  // with nothing written, kAfterCommit fails it after it is durable. Not
  // owned; nullptr (the default) injects nothing. Must outlive the store.
  FaultInjector* faults = nullptr;

  absl::Status Validate() const;
};

class SqliteMapStore final : public MapStore {
 public:
  // Opens (creating if needed) and migrates the database at `path`; ":memory:"
  // gives a private in-memory database.
  static absl::StatusOr<std::unique_ptr<SqliteMapStore>> Open(const std::string& path,
                                                              const SqliteOptions& options);
  ~SqliteMapStore() override;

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

  // PRAGMA integrity_check and foreign_key_check; DATA_LOSS listing the
  // problems found. For operators ("is this file sound?") and tests.
  absl::Status CheckIntegrity();

 private:
  // A connection and the mutex that serialises its use.
  struct Guarded {
    absl::Mutex mu;
    std::unique_ptr<sqlite_internal::Connection> db ABSL_PT_GUARDED_BY(mu);
  };

  SqliteMapStore(const SqliteOptions& options);
  Guarded& reads() { return reader_ != nullptr ? *reader_ : writer_; }

  const Clock* clock_;
  std::unique_ptr<Clock> owned_clock_;
  FaultInjector* const faults_;
  Guarded writer_;
  std::unique_ptr<Guarded> reader_;  // Null: reads use writer_.
};

}  // namespace loopmap

#endif  // LOOPMAP_STORAGE_SQLITE_SQLITE_MAP_STORE_H_
