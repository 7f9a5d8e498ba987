#include "server/stored_keyframe.h"

#include "absl/strings/str_cat.h"

namespace loopmap {

absl::StatusOr<v1::Keyframe> StoredKeyframe(MapStore& store, const std::string& map_name,
                                            int64_t node) {
  absl::StatusOr<MapRecord> map = store.GetMap(map_name);
  if (!map.ok()) return map.status();
  GraphPageRequest request;
  if (node > 0) request.after_node = NodeId(node - 1);
  request.with_edges = false;
  request.limit = 1;
  absl::StatusOr<GraphPage> page = store.ReadGraph(map->id, request);
  if (!page.ok()) return page.status();
  if (page->nodes.empty() || page->nodes[0].id.value() != node) {
    return absl::NotFoundError(absl::StrCat("map \"", map_name, "\" has no node ", node));
  }
  const NodeRecord& record = page->nodes[0];
  absl::StatusOr<std::optional<JournalEntry>> entry =
      store.FindJournal(map->id, record.robot_id, record.seq);
  if (!entry.ok()) return entry.status();
  v1::Keyframe keyframe;
  if (!entry->has_value() || !keyframe.ParseFromString((*entry)->input)) {
    return absl::NotFoundError(absl::StrCat("node ", node, " has no stored keyframe"));
  }
  return keyframe;
}

}  // namespace loopmap
