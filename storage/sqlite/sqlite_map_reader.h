// The SQL that reads maps back into records, for SqliteMapStore.
//
// Each function runs its queries on `db`, which the caller holds exclusively
// and, for multi-query reads, inside one read transaction. Rows that do not
// parse (unknown enum text, a NULL where a number belongs, a bad covariance
// blob) are DATA_LOSS naming the map and row.
#ifndef LOOPMAP_STORAGE_SQLITE_SQLITE_MAP_READER_H_
#define LOOPMAP_STORAGE_SQLITE_SQLITE_MAP_READER_H_

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "storage/map_store.h"
#include "storage/sqlite/sqlite_connection.h"

namespace loopmap::sqlite_internal {

// Which rows a read sees: those with version <= `version`, from abandoned
// versions only when `include_abandoned`.
struct VersionView {
  VersionId version;  // Invalid: the map has no versions; nothing is visible.
  bool include_abandoned = false;
};

absl::StatusOr<std::vector<MapRecord>> ReadMaps(Connection& db);
absl::StatusOr<std::optional<MapRecord>> FindMapByName(Connection& db, const std::string& name);
// NOT_FOUND names the map.
absl::StatusOr<MapRecord> ReadMap(Connection& db, MapId map);

// `requested` invalid means the head. NOT_FOUND for a version not in the map.
absl::StatusOr<VersionView> ResolveVersion(Connection& db, MapId map, VersionId requested);

// Appends up to `limit` (negative: all) visible nodes with id > after_node.
absl::Status ReadNodes(Connection& db, MapId map, const VersionView& view, int64_t after_node,
                       int64_t limit, std::vector<NodeRecord>* nodes);
absl::Status ReadEdges(Connection& db, MapId map, const VersionView& view, int64_t after_edge,
                       int64_t limit, std::vector<StoredEdge>* edges);
absl::Status ReadDescriptors(Connection& db, MapId map, const VersionView& view,
                             std::vector<DescriptorRecord>* descriptors);

// All closures of the map by id, or only `only` when given.
absl::StatusOr<std::vector<ClosureRecord>> ReadClosures(Connection& db, MapId map,
                                                        std::optional<ClosureId> only);
// Every audit row for `query`, in the order recorded.
absl::StatusOr<std::vector<CandidateAudit>> ReadAudit(Connection& db, MapId map, NodeId query);
// The closure's rows of closure_transitions, oldest first.
absl::StatusOr<std::vector<ClosureTransition>> ReadTransitions(Connection& db, MapId map,
                                                               ClosureId closure);
// By version, abandoned ones included (with their state and reason).
absl::StatusOr<std::vector<VersionRecord>> ReadVersions(Connection& db, MapId map);
// The highest version of the map, abandoned or not; invalid when none.
absl::StatusOr<VersionId> ReadLastVersion(Connection& db, MapId map);
// Oldest first; revocations from the closure_transitions rows linked to each.
absl::StatusOr<std::vector<RestorationRecord>> ReadRestorations(Connection& db, MapId map);
absl::StatusOr<std::vector<ApprovalRecord>> ReadApprovals(Connection& db, MapId map);
absl::StatusOr<std::optional<JournalEntry>> ReadJournal(Connection& db, MapId map,
                                                        const std::string& robot_id, int64_t seq);
absl::StatusOr<std::vector<std::pair<std::string, int64_t>>> ReadLastSeq(Connection& db, MapId map);

}  // namespace loopmap::sqlite_internal

#endif  // LOOPMAP_STORAGE_SQLITE_SQLITE_MAP_READER_H_
