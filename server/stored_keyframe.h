// The keyframe a node was made from, as the robot sent it: its journal row's
// input. The server keeps what it needs of an image (features, signature),
// not the image; the journal keeps the whole input for replay, so the audit
// page draws nodes from it.
#ifndef LOOPMAP_SERVER_STORED_KEYFRAME_H_
#define LOOPMAP_SERVER_STORED_KEYFRAME_H_

#include <cstdint>
#include <string>

#include "absl/status/statusor.h"
#include "loopmap/v1/map_service.pb.h"
#include "storage/map_store.h"

namespace loopmap {

// NOT_FOUND for an unknown map or node, or a node without a journal row
// (a restoration's forced input keeps its row, so every streamed node has one).
absl::StatusOr<v1::Keyframe> StoredKeyframe(MapStore& store, const std::string& map_name,
                                            int64_t node);

}  // namespace loopmap

#endif  // LOOPMAP_SERVER_STORED_KEYFRAME_H_
