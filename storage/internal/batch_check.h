// CheckBatch: the shape rules every MapStore enforces on a Commit() batch
// before touching storage, so all backends reject the same batches with the
// same INVALID_ARGUMENT.
//
// Rules: graph rows (node, edges, descriptors, pose updates, closure) need the
// edit's version; a node needs a created_version and a closure an id and a
// created_version; no number is NaN (SQLite would store NULL). An edit with an
// invalid version id and nothing else is a journal-only entry. Closure changes
// need the edit's version and a closure id; a restoration needs a
// restored_version, a closure, valid revoked closure ids and replayed_inputs
// >= 0 (an item with a restoration and an empty edit is a pure restoration).
#ifndef LOOPMAP_STORAGE_INTERNAL_BATCH_CHECK_H_
#define LOOPMAP_STORAGE_INTERNAL_BATCH_CHECK_H_

#include <span>
#include <string>

#include "absl/status/status.h"
#include "storage/map_store.h"

namespace loopmap::storage_internal {

absl::Status CheckBatch(MapId map, std::span<const JournaledEdit> batch);

// "input 2 (robot "r1" seq 7) of a commit to map 3", for error messages.
std::string DescribeItem(MapId map, size_t index, const JournalEntry& journal);

}  // namespace loopmap::storage_internal

#endif  // LOOPMAP_STORAGE_INTERNAL_BATCH_CHECK_H_
