#include "storage/memory/memory_map_store.h"

#include <algorithm>
#include <limits>
#include <set>

#include "absl/strings/str_cat.h"
#include "base/status_macros.h"
#include "storage/internal/batch_check.h"

namespace loopmap {
namespace {

using NodeKey = std::pair<int64_t, int64_t>;  // (node id, version)

struct View {
  VersionId version;  // Invalid: nothing visible.
  bool include_abandoned = false;
};

}  // namespace

struct MemoryMapStore::MapData {
  struct Pose {
    Pose2 T_world_node;
    double variance = 0.0;
  };
  struct Descriptor {
    int64_t version;
    DescriptorRecord record;
  };

  MapRecord record;
  std::map<int64_t, VersionRecord> versions;  // With their abandoned state and reason.
  std::map<NodeKey, NodeRecord> nodes;        // (id, created_version) -> record as created.
  std::map<NodeKey, Pose> poses;              // (id, version) -> pose from that version on.
  std::map<int64_t, StoredEdge> edges;
  std::vector<Descriptor> descriptors;  // In commit order.
  std::map<int64_t, ClosureRecord> closures;
  std::vector<Transition> transitions;
  std::vector<CandidateAudit> audit;  // In commit order.
  std::map<std::pair<std::string, int64_t>, JournalEntry> journal;
  std::vector<RestorationRecord> restorations;  // Oldest first.
  std::vector<ApprovalRecord> approvals;        // Oldest first.

  bool Visible(int64_t version, const View& view) const {
    if (!view.version.valid() || version > view.version.value()) return false;
    if (view.include_abandoned) return true;
    auto it = versions.find(version);
    return it == versions.end() || !it->second.abandoned;
  }

  absl::StatusOr<View> Resolve(VersionId requested) const {
    View view;
    if (!requested.valid()) {
      for (auto it = versions.rbegin(); it != versions.rend(); ++it) {
        if (!it->second.abandoned) {
          view.version = it->second.id;
          break;
        }
      }
    } else {
      auto it = versions.find(requested.value());
      if (it == versions.end()) {
        return absl::NotFoundError(absl::StrCat("version ", requested.value(), " of map ",
                                                record.id.value(), " not found"));
      }
      view.version = requested;
      view.include_abandoned = it->second.abandoned;
    }
    if (!std::any_of(versions.begin(), versions.end(),
                     [](const auto& v) { return v.second.abandoned; })) {
      view.include_abandoned = true;
    }
    return view;
  }

  // Up to `limit` (negative: all) visible nodes with id > after_node, posed at the view.
  absl::Status Nodes(const View& view, int64_t after_node, int64_t limit,
                     std::vector<NodeRecord>* out) const {
    if (!view.version.valid()) return absl::OkStatus();
    for (auto it = nodes.upper_bound({after_node, std::numeric_limits<int64_t>::max()});
         it != nodes.end() && (limit < 0 || static_cast<int64_t>(out->size()) < limit); ++it) {
      if (!Visible(it->first.second, view)) continue;
      NodeRecord node = it->second;
      const Pose* pose = nullptr;
      for (auto p = poses.upper_bound({node.id.value(), view.version.value()});
           p != poses.begin();) {
        --p;
        if (p->first.first != node.id.value()) break;
        if (Visible(p->first.second, view)) {
          pose = &p->second;
          break;
        }
      }
      if (pose == nullptr) {
        return absl::DataLossError(absl::StrCat("map ", record.id.value(), " node ",
                                                node.id.value(), " has no pose at version ",
                                                view.version.value()));
      }
      node.T_world_node = pose->T_world_node;
      node.variance = pose->variance;
      out->push_back(std::move(node));
    }
    return absl::OkStatus();
  }

  void Edges(const View& view, int64_t after_edge, int64_t limit,
             std::vector<StoredEdge>* out) const {
    if (!view.version.valid()) return;
    for (auto it = edges.upper_bound(after_edge);
         it != edges.end() && (limit < 0 || static_cast<int64_t>(out->size()) < limit); ++it) {
      if (Visible(it->second.created_version.value(), view)) out->push_back(it->second);
    }
  }
};

MemoryMapStore::MemoryMapStore(const Clock* clock) : clock_(clock) {
  if (clock_ == nullptr) {
    owned_clock_ = std::make_unique<SystemClock>();
    clock_ = owned_clock_.get();
  }
}

MemoryMapStore::~MemoryMapStore() = default;

MemoryMapStore::MapData* MemoryMapStore::FindLocked(MapId map) {
  if (map.value() < 1 || map.value() > static_cast<int64_t>(maps_.size())) return nullptr;
  return maps_[map.value() - 1].get();  // Null once deleted.
}

absl::Status MemoryMapStore::DeleteMap(MapId map) {
  absl::MutexLock lock(&mu_);
  if (FindLocked(map) == nullptr) {
    return absl::NotFoundError(
        absl::StrCat("delete map ", map.value(), ": map ", map.value(), " not found"));
  }
  maps_[map.value() - 1].reset();  // The slot stays: ids index maps_.
  return absl::OkStatus();
}

absl::StatusOr<MapRecord> MemoryMapStore::CreateMap(const std::string& name,
                                                    const std::string& options) {
  if (name.empty()) return absl::InvalidArgumentError("map name must not be empty");
  absl::MutexLock lock(&mu_);
  for (const auto& data : maps_) {
    if (data != nullptr && data->record.name == name) {
      return absl::AlreadyExistsError(
          absl::StrCat("create map \"", name, "\": map \"", name, "\" already exists"));
    }
  }
  auto data = std::make_unique<MapData>();
  data->record.id = MapId(static_cast<int64_t>(maps_.size()) + 1);
  data->record.name = name;
  data->record.options = options;
  data->record.created_micros = clock_->NowMicros();
  maps_.push_back(std::move(data));
  return maps_.back()->record;
}

absl::StatusOr<std::vector<MapRecord>> MemoryMapStore::ListMaps() {
  absl::MutexLock lock(&mu_);
  std::vector<MapRecord> maps;
  for (const auto& data : maps_) {
    if (data != nullptr) maps.push_back(data->record);
  }
  return maps;
}

absl::StatusOr<MapRecord> MemoryMapStore::GetMap(const std::string& name) {
  absl::MutexLock lock(&mu_);
  for (const auto& data : maps_) {
    if (data != nullptr && data->record.name == name) return data->record;
  }
  return absl::NotFoundError(absl::StrCat("map \"", name, "\" not found"));
}

// The constraint failures SQLite's schema would raise, as INTERNAL, and the
// NOT_FOUND errors of restorations, replays and closure changes that name
// what is missing, checked against the map as the batch would leave it.
absl::Status MemoryMapStore::ConflictsLocked(const MapData& data,
                                             std::span<const JournaledEdit> batch) const {
  std::set<std::pair<std::string, int64_t>> journal;
  std::set<int64_t> versions;
  std::set<NodeKey> nodes;
  std::set<int64_t> closures;
  auto version_exists = [&](VersionId v) {
    return data.versions.contains(v.value()) || versions.contains(v.value());
  };
  auto closure_exists = [&](ClosureId c) {
    return data.closures.contains(c.value()) || closures.contains(c.value());
  };
  const int64_t map = data.record.id.value();
  auto closure_not_found = [&](ClosureId c) {
    return absl::StrCat("closure ", c.value(), " of map ", map, " not found");
  };
  for (size_t i = 0; i < batch.size(); ++i) {
    const JournaledEdit& item = batch[i];
    const KeyframeEdit& edit = item.edit;
    auto fail = [&](absl::StatusCode code, absl::string_view what) {
      return absl::Status(
          code, absl::StrCat(storage_internal::DescribeItem(data.record.id, i, item.journal), ": ",
                             what));
    };
    if (item.restoration) {
      const RestorationRecord& restoration = *item.restoration;
      const std::string context =
          absl::StrCat("restoration to version ", restoration.restored_version.value(), ": ");
      if (!version_exists(restoration.restored_version)) {
        return fail(absl::StatusCode::kNotFound,
                    absl::StrCat(context, "version ", restoration.restored_version.value(),
                                 " of map ", map, " not found"));
      }
      for (const ClosureStateChange& change : restoration.revocations) {
        if (!closure_exists(change.closure)) {
          return fail(absl::StatusCode::kNotFound,
                      absl::StrCat(context, "revocation of closure ", change.closure.value(), ": ",
                                   closure_not_found(change.closure)));
        }
      }
    }
    if ((!item.restoration && !item.approval) || !item.journal.robot_id.empty()) {
      const std::pair<std::string, int64_t> key(item.journal.robot_id, item.journal.seq);
      if (item.replay) {
        if (!data.journal.contains(key) && !journal.contains(key)) {
          return fail(
              absl::StatusCode::kNotFound,
              absl::StrCat("journal replay: no journal entry for robot \"", item.journal.robot_id,
                           "\" seq ", item.journal.seq, " to replay"));
        }
      } else if (data.journal.contains(key) || !journal.insert(key).second) {
        return fail(absl::StatusCode::kInternal,
                    "journal: duplicate entry (UNIQUE map_id, robot_id, seq)");
      }
    }
    if (edit.version.id.valid()) {
      if (version_exists(edit.version.id)) {
        return fail(absl::StatusCode::kInternal,
                    absl::StrCat("version ", edit.version.id.value(), ": already exists"));
      }
      versions.insert(edit.version.id.value());
    }
    if (edit.node.id.valid()) {
      const NodeKey node_key(edit.node.id.value(), edit.node.created_version.value());
      if (data.nodes.contains(node_key) || !nodes.insert(node_key).second) {
        return fail(absl::StatusCode::kInternal,
                    absl::StrCat("node ", edit.node.id.value(), ": already exists at version ",
                                 edit.node.created_version.value()));
      }
      if (!version_exists(edit.node.created_version)) {
        return fail(absl::StatusCode::kInternal,
                    absl::StrCat("node ", edit.node.id.value(), ": created_version ",
                                 edit.node.created_version.value(), " does not exist"));
      }
    }
    for (const ClosureRecord* closure : ClosuresOf(edit)) {
      if (!version_exists(closure->created_version)) {
        return fail(absl::StatusCode::kInternal,
                    absl::StrCat("closure ", closure->id.value(), ": created_version ",
                                 closure->created_version.value(), " does not exist"));
      }
      closures.insert(closure->id.value());
    }
    for (const ClosureStateChange& change : edit.closure_changes) {
      if (!closure_exists(change.closure)) {
        return fail(absl::StatusCode::kNotFound,
                    absl::StrCat("state change of closure ", change.closure.value(), ": ",
                                 closure_not_found(change.closure)));
      }
    }
  }
  return absl::OkStatus();
}

void MemoryMapStore::ApplyLocked(MapData& data, std::span<const JournaledEdit> batch) {
  int64_t next_edge_id = data.edges.empty() ? 0 : data.edges.rbegin()->first + 1;
  // Sets the closure's state and reason and records the transition (always,
  // as SQLite does).
  auto change_closure = [&](const ClosureStateChange& change, VersionId version,
                            int64_t at_micros) {
    ClosureRecord& closure = data.closures.at(change.closure.value());
    data.transitions.push_back({change.closure, closure.state, change.to, version, change.actor,
                                change.reason, at_micros});
    closure.state = change.to;
    closure.reason = change.reason;
  };
  for (const JournaledEdit& item : batch) {
    const KeyframeEdit& edit = item.edit;
    const int64_t version = edit.version.id.value();
    if (item.restoration) {
      const RestorationRecord& restoration = *item.restoration;
      for (auto it = data.versions.upper_bound(restoration.restored_version.value());
           it != data.versions.end(); ++it) {
        if (it->second.abandoned) continue;
        it->second.abandoned = true;
        it->second.abandoned_reason = restoration.reason;
      }
      data.restorations.push_back(restoration);
      const VersionId at =
          restoration.new_head.valid() ? restoration.new_head : restoration.restored_version;
      for (const ClosureStateChange& change : restoration.revocations) {
        change_closure(change, at, restoration.at_micros);
      }
    }
    if ((!item.restoration && !item.approval) || !item.journal.robot_id.empty()) {
      if (item.replay) {
        JournalEntry& entry = data.journal.at({item.journal.robot_id, item.journal.seq});
        entry.response = item.journal.response;
        entry.planner = item.journal.planner;
      } else {
        data.journal[{item.journal.robot_id, item.journal.seq}] = item.journal;
      }
    }
    if (edit.version.id.valid()) {
      VersionRecord& record = data.versions[version];
      record = edit.version;
      record.abandoned = false;  // Written active, as SQLite's default.
      record.abandoned_reason.clear();
    }
    if (edit.node.id.valid()) {
      const NodeRecord& node = edit.node;
      data.nodes[{node.id.value(), node.created_version.value()}] = node;
      data.poses[{node.id.value(), node.created_version.value()}] = {node.T_world_node,
                                                                     node.variance};
    }
    for (const GraphEdge* edge : EdgesOf(edit)) {
      data.edges[next_edge_id] = StoredEdge{next_edge_id, *edge, edit.version.id};
      ++next_edge_id;
    }
    for (const DescriptorRecord& descriptor : edit.descriptors) {
      data.descriptors.push_back({version, descriptor});
    }
    for (const CandidateAudit& audit : edit.audit) data.audit.push_back(audit);
    for (const ClosureRecord* written : ClosuresOf(edit)) {
      const ClosureRecord& closure = *written;
      std::optional<ClosureState> old_state;
      if (auto it = data.closures.find(closure.id.value()); it != data.closures.end()) {
        old_state = it->second.state;
      }
      data.closures[closure.id.value()] = closure;
      if (old_state != closure.state) {
        data.transitions.push_back({closure.id, old_state, closure.state, edit.version.id,
                                    ClosureDetectorText(closure), closure.reason,
                                    edit.version.created_micros});
      }
    }
    for (const ClosureStateChange& change : edit.closure_changes) {
      change_closure(change, edit.version.id, edit.version.created_micros);
    }
    for (const PoseUpdate& update : edit.pose_updates) {
      data.poses[{update.node.value(), version}] = {update.T_world_node, update.variance};
    }
    if (item.approval) data.approvals.push_back(*item.approval);
  }
}

absl::Status MemoryMapStore::Commit(MapId map, std::span<const JournaledEdit> batch) {
  LM_RETURN_IF_ERROR(storage_internal::CheckBatch(map, batch));
  absl::MutexLock lock(&mu_);
  const std::string context =
      absl::StrCat("commit of ", batch.size(), " inputs to map ", map.value());
  MapData* data = FindLocked(map);
  if (data == nullptr) {
    return absl::NotFoundError(absl::StrCat(context, ": map ", map.value(), " not found"));
  }
  if (failure_) {
    if (failure_->remaining_successes > 0) {
      --failure_->remaining_successes;
    } else {
      absl::Status status(failure_->status.code(),
                          absl::StrCat(context, ": ", failure_->status.message()));
      if (!failure_->sticky) failure_.reset();
      return status;
    }
  }
  if (absl::Status status = ConflictsLocked(*data, batch); !status.ok()) {
    return absl::Status(status.code(), absl::StrCat(context, ": ", status.message()));
  }
  ApplyLocked(*data, batch);
  ++successful_commits_;
  return absl::OkStatus();
}

absl::StatusOr<LoadedMap> MemoryMapStore::LoadMap(MapId map) {
  absl::MutexLock lock(&mu_);
  const MapData* data = FindLocked(map);
  if (data == nullptr) {
    return absl::NotFoundError(
        absl::StrCat("load map ", map.value(), ": map ", map.value(), " not found"));
  }
  LoadedMap loaded;
  loaded.map = data->record;
  LM_ASSIGN_OR_RETURN(const View view, data->Resolve(VersionId()));
  loaded.head = view.version;
  if (!data->versions.empty()) loaded.last_version = VersionId(data->versions.rbegin()->first);
  LM_RETURN_IF_ERROR(data->Nodes(view, -1, -1, &loaded.nodes));
  data->Edges(view, -1, -1, &loaded.edges);
  std::vector<MapData::Descriptor> descriptors;
  for (const MapData::Descriptor& d : data->descriptors) {
    if (data->Visible(d.version, view)) descriptors.push_back(d);
  }
  std::stable_sort(descriptors.begin(), descriptors.end(),
                   [](const auto& a, const auto& b) { return a.record.node < b.record.node; });
  for (MapData::Descriptor& d : descriptors) loaded.descriptors.push_back(std::move(d.record));
  for (const auto& [id, closure] : data->closures) loaded.closures.push_back(closure);
  for (const auto& [key, entry] : data->journal) {
    if (loaded.last_seq.empty() || loaded.last_seq.back().first != key.first) {
      loaded.last_seq.emplace_back(key.first, key.second);
    } else {
      loaded.last_seq.back().second = key.second;  // Keys are sorted by seq.
    }
  }
  return loaded;
}

absl::StatusOr<std::optional<JournalEntry>> MemoryMapStore::FindJournal(MapId map,
                                                                        const std::string& robot_id,
                                                                        int64_t seq) {
  absl::MutexLock lock(&mu_);
  const MapData* data = FindLocked(map);
  if (data == nullptr) return absl::NotFoundError(absl::StrCat("map ", map.value(), " not found"));
  auto it = data->journal.find({robot_id, seq});
  if (it == data->journal.end()) return std::nullopt;
  return it->second;
}

absl::StatusOr<GraphPage> MemoryMapStore::ReadGraph(MapId map, const GraphPageRequest& request) {
  if (request.limit <= 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("graph page limit must be positive, got ", request.limit));
  }
  absl::MutexLock lock(&mu_);
  const MapData* data = FindLocked(map);
  if (data == nullptr) return absl::NotFoundError(absl::StrCat("map ", map.value(), " not found"));
  LM_ASSIGN_OR_RETURN(const View view, data->Resolve(request.version));
  GraphPage page;
  page.version = view.version;
  const int64_t limit = static_cast<int64_t>(request.limit) + 1;
  constexpr int64_t kFirst = std::numeric_limits<int64_t>::min();
  LM_RETURN_IF_ERROR(data->Nodes(view, request.after_node ? request.after_node->value() : kFirst,
                                 limit, &page.nodes));
  if (request.with_edges)
    data->Edges(view, request.after_edge.value_or(kFirst), limit, &page.edges);
  const size_t max = static_cast<size_t>(request.limit);
  page.more_nodes = page.nodes.size() > max;
  page.more_edges = page.edges.size() > max;
  if (page.more_nodes) page.nodes.resize(max);
  if (page.more_edges) page.edges.resize(max);
  return page;
}

absl::StatusOr<std::vector<VersionRecord>> MemoryMapStore::ListVersions(MapId map) {
  absl::MutexLock lock(&mu_);
  const MapData* data = FindLocked(map);
  if (data == nullptr) return absl::NotFoundError(absl::StrCat("map ", map.value(), " not found"));
  std::vector<VersionRecord> versions;
  for (const auto& [id, version] : data->versions) versions.push_back(version);
  return versions;
}

absl::StatusOr<std::vector<ClosureRecord>> MemoryMapStore::ListClosures(MapId map) {
  absl::MutexLock lock(&mu_);
  const MapData* data = FindLocked(map);
  if (data == nullptr) return absl::NotFoundError(absl::StrCat("map ", map.value(), " not found"));
  std::vector<ClosureRecord> closures;
  for (const auto& [id, closure] : data->closures) closures.push_back(closure);
  return closures;
}

absl::StatusOr<ClosureDetail> MemoryMapStore::GetClosure(MapId map, ClosureId id) {
  absl::MutexLock lock(&mu_);
  const MapData* data = FindLocked(map);
  if (data == nullptr) return absl::NotFoundError(absl::StrCat("map ", map.value(), " not found"));
  auto it = data->closures.find(id.value());
  if (it == data->closures.end()) {
    return absl::NotFoundError(
        absl::StrCat("closure ", id.value(), " of map ", map.value(), " not found"));
  }
  ClosureDetail detail;
  detail.closure = it->second;
  for (const CandidateAudit& audit : data->audit) {
    if (audit.query == detail.closure.query) detail.audit.push_back(audit);
  }
  for (const Transition& t : data->transitions) {
    if (t.closure == id) {
      detail.transitions.push_back({t.from, t.to, t.version, t.actor, t.reason, t.at_micros});
    }
  }
  return detail;
}

void MemoryMapStore::FailCommitAfter(int n, absl::Status status, bool sticky) {
  absl::MutexLock lock(&mu_);
  failure_ = FailurePlan{std::max(n, 0), std::move(status), sticky};
}

void MemoryMapStore::ClearCommitFailure() {
  absl::MutexLock lock(&mu_);
  failure_.reset();
}

int MemoryMapStore::successful_commits() const {
  absl::MutexLock lock(&mu_);
  return successful_commits_;
}

absl::Status MemoryMapStore::MarkAbandoned(MapId map, VersionId version,
                                           const std::string& reason) {
  absl::MutexLock lock(&mu_);
  MapData* data = FindLocked(map);
  if (data == nullptr) return absl::NotFoundError(absl::StrCat("map ", map.value(), " not found"));
  auto it = data->versions.find(version.value());
  if (it == data->versions.end()) {
    return absl::NotFoundError(
        absl::StrCat("version ", version.value(), " of map ", map.value(), " not found"));
  }
  it->second.abandoned = true;
  it->second.abandoned_reason = reason;
  return absl::OkStatus();
}

absl::StatusOr<std::vector<RestorationRecord>> MemoryMapStore::ListRestorations(MapId map) {
  absl::MutexLock lock(&mu_);
  const MapData* data = FindLocked(map);
  if (data == nullptr) return absl::NotFoundError(absl::StrCat("map ", map.value(), " not found"));
  return data->restorations;
}

absl::StatusOr<std::vector<ApprovalRecord>> MemoryMapStore::ListApprovals(MapId map) {
  absl::MutexLock lock(&mu_);
  const MapData* data = FindLocked(map);
  if (data == nullptr) return absl::NotFoundError(absl::StrCat("map ", map.value(), " not found"));
  return data->approvals;
}

absl::StatusOr<std::vector<MemoryMapStore::Transition>> MemoryMapStore::ClosureTransitions(
    MapId map, ClosureId id) {
  absl::MutexLock lock(&mu_);
  const MapData* data = FindLocked(map);
  if (data == nullptr) return absl::NotFoundError(absl::StrCat("map ", map.value(), " not found"));
  std::vector<Transition> transitions;
  for (const Transition& t : data->transitions) {
    if (t.closure == id) transitions.push_back(t);
  }
  return transitions;
}

}  // namespace loopmap
