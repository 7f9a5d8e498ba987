// RebuildMapEngine: a map's engine as it stood when the map was last written,
// from what the store holds: nodes, edges and closures at head, each node's
// descriptors decoded again (signatures, features, depth, scans and their
// Scan Context), every robot's planner where its last ack left it, the inputs
// restorations forced, and the restoration point of each closure still
// pending.
//
// Errors: DATA_LOSS naming the map for descriptors of unknown nodes, node ids
// that are not dense, and stored blobs or acks that do not decode.
#ifndef LOOPMAP_CORE_ENGINE_MAP_REBUILD_H_
#define LOOPMAP_CORE_ENGINE_MAP_REBUILD_H_

#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/engine/engine_options.h"
#include "core/engine/map_engine.h"
#include "core/engine/restoration.h"
#include "core/map_edit.h"

namespace loopmap {

// A map as stored, at its head.
struct StoredMap {
  MapId id;
  std::string name;
  VersionId head;                 // Invalid when the map has no versions yet.
  VersionId last_version;         // Highest ever written, abandoned ones included.
  std::vector<NodeRecord> nodes;  // By id; poses and variances at head.
  std::vector<GraphEdge> edges;
  std::vector<DescriptorRecord> descriptors;
  std::vector<ClosureRecord> closures;
  std::vector<RestorationRecord> restorations;  // Oldest first.
  std::vector<ApprovalRecord> approvals;        // Oldest first.
};

absl::StatusOr<std::unique_ptr<MapEngine>> RebuildMapEngine(StoredMap map,
                                                            const EngineOptions& options,
                                                            MapHistory& history);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_ENGINE_MAP_REBUILD_H_
