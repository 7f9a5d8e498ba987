// StoreHistory: a map's past (core/engine/restoration.h's MapHistory) as the
// store holds it: each journaled input decoded and prepared again, the nodes
// of a version, each robot's planner state from the ack its keyframe got,
// and the version tree. It remembers the bytes of every input it read, so the
// restoration's journal rows carry them unchanged.
//
// Thread-safety: none; used by the map's writer for one restoration.
#ifndef LOOPMAP_SERVER_STORE_HISTORY_H_
#define LOOPMAP_SERVER_STORE_HISTORY_H_

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "core/engine/engine_options.h"
#include "core/engine/restoration.h"
#include "storage/map_store.h"

namespace loopmap {

class StoreHistory final : public MapHistory {
 public:
  // `store`, `map` and `options` must outlive it.
  StoreHistory(MapStore& store, const MapRecord& map, const EngineOptions& options)
      : store_(store), map_(map), options_(options) {}

  absl::StatusOr<PreparedKeyframe> JournaledInput(const NodeRecord& node) override;
  absl::StatusOr<std::vector<NodeRecord>> NodesAt(VersionId version, size_t* edge_count) override;
  absl::StatusOr<PlannerState> PlannerAfter(const std::string& robot_id, int64_t seq) override;
  absl::StatusOr<VersionId> ParentOf(VersionId version) override;

  // The bytes of an input JournaledInput read (empty for any other).
  std::string TakeInputBytes(const std::string& robot_id, int64_t seq);

  // Inputs of the writer's batch not committed yet, read before the store:
  // a restoration replays them too. Not owned; null for none.
  void SetUncommitted(const std::vector<JournaledEdit>* batch) { uncommitted_ = batch; }

 private:
  MapStore& store_;
  const MapRecord& map_;
  const EngineOptions& options_;
  const std::vector<JournaledEdit>* uncommitted_ = nullptr;
  absl::flat_hash_map<std::pair<std::string, int64_t>, std::string> input_bytes_;
};

}  // namespace loopmap

#endif  // LOOPMAP_SERVER_STORE_HISTORY_H_
