// WriteBatch: the SQL that persists one Commit() batch, inside a write
// transaction the caller has opened (and rolls back on error).
//
// Per input: first its restoration, if any (abandons the active versions
// after the restoration point with its reason, inserts the restorations row,
// applies each revocation as a closure state change with a transition linked
// to the restoration, at version new_head, or restored_version when new_head
// is invalid); the journal row (a replay updates the existing row's response,
// NOT_FOUND when there is none; a pure restoration with an empty robot_id has
// no journal row); the version; the node with its creation pose;
// the odometry and loop edges (edge ids assigned here, dense per map); the
// descriptors; the candidate audit; the closure (inserted, or updated when its
// id exists) with a closure_transitions row whenever its state changes
// (including creation); the edit's closure changes (state and reason set, a
// transition at the edit's version, NOT_FOUND for an unknown closure); the
// pose updates, stamped with the edit's version.
// Thread-safety: uses `db`, which the caller holds exclusively.
#ifndef LOOPMAP_STORAGE_SQLITE_SQLITE_EDIT_WRITER_H_
#define LOOPMAP_STORAGE_SQLITE_SQLITE_EDIT_WRITER_H_

#include <span>

#include "absl/status/status.h"
#include "storage/map_store.h"
#include "storage/sqlite/sqlite_connection.h"

namespace loopmap::sqlite_internal {

// NOT_FOUND for an unknown map; otherwise errors carry the failing input.
absl::Status WriteBatch(Connection& db, MapId map, std::span<const JournaledEdit> batch);

}  // namespace loopmap::sqlite_internal

#endif  // LOOPMAP_STORAGE_SQLITE_SQLITE_EDIT_WRITER_H_
