#include "server/map_session.h"

#include <cmath>
#include <future>
#include <utility>

#include "absl/strings/str_format.h"
#include "base/status_macros.h"
#include "core/appearance/haar_signature.h"
#include "core/engine/keyframe_processor.h"
#include "core/engine/scan_codec.h"
#include "core/verification/feature_codec.h"
#include "server/proto_convert.h"
#include "server/restoration.h"

namespace loopmap {
namespace {

absl::StatusOr<std::unique_ptr<MapState>> BuildState(const LoadedMap& loaded,
                                                     const EngineOptions& options) {
  auto state = std::make_unique<MapState>(loaded.map.id, loaded.map.name, options.haar.weight_set);
  // Descriptors arrive grouped by node; index them once.
  std::vector<NodeDescriptors> descriptors(loaded.nodes.size());
  for (const DescriptorRecord& descriptor : loaded.descriptors) {
    const size_t node = static_cast<size_t>(descriptor.node.value());
    if (node >= loaded.nodes.size()) {
      return absl::DataLossError(
          absl::StrFormat("map \"%s\": descriptor for unknown node %d", loaded.map.name, node));
    }
    if (descriptor.kind == "haar") {
      LM_ASSIGN_OR_RETURN(descriptors[node].signature, DecodeHaarSignature(descriptor.data));
    } else if (descriptor.kind == "orb") {
      LM_ASSIGN_OR_RETURN(descriptors[node].features, DecodeFeatures(descriptor.data));
    } else if (descriptor.kind == "bow") {
      descriptors[node].bag_of_words = true;
    } else if (descriptor.kind == "depth") {
      LM_ASSIGN_OR_RETURN(descriptors[node].depth, DecodeDepth(descriptor.data));
    } else if (descriptor.kind == "scan") {
      LM_ASSIGN_OR_RETURN(StoredScan scan, DecodeScan(descriptor.data));
      LM_ASSIGN_OR_RETURN(descriptors[node].scan_context,
                          MakeScanContext(scan.angle_min, scan.angle_increment, scan.ranges,
                                          options.laser.descriptor));
      descriptors[node].scan_points =
          ScanToPoints(scan.angle_min, scan.angle_increment, scan.ranges);
    }
  }
  for (size_t i = 0; i < loaded.nodes.size(); ++i) {
    if (loaded.nodes[i].id.value() != static_cast<int64_t>(i)) {
      return absl::DataLossError(
          absl::StrFormat("map \"%s\": node ids are not dense at %d", loaded.map.name, i));
    }
    state->RestoreNode(loaded.nodes[i], std::move(descriptors[i]));
  }
  for (const StoredEdge& edge : loaded.edges) state->RestoreEdge(edge.edge);
  for (const ClosureRecord& closure : loaded.closures) state->RestoreClosure(closure);
  state->RestoreHead(loaded.head, loaded.last_version);
  return state;
}

}  // namespace

absl::Status MapSessionOptions::Validate() const {
  LM_RETURN_IF_ERROR(engine.Validate());
  if (max_batch < 1) return absl::InvalidArgumentError("session.max_batch must be >= 1");
  return absl::OkStatus();
}

absl::StatusOr<std::unique_ptr<MapSession>> MapSession::Open(MapStore* store, const MapRecord& map,
                                                             const MapSessionOptions& options,
                                                             const Clock* clock) {
  LM_RETURN_IF_ERROR(options.Validate());
  LM_ASSIGN_OR_RETURN(LoadedMap loaded, store->LoadMap(map.id));
  LM_ASSIGN_OR_RETURN(std::unique_ptr<MapState> state, BuildState(loaded, options.engine));
  // Each robot's planner resumes from the navigation its last ack carried.
  absl::flat_hash_map<std::string, v1::NavigationTarget> navigation;
  for (const std::string& robot_id : state->robot_ids()) {
    LM_ASSIGN_OR_RETURN(std::optional<JournalEntry> entry,
                        store->FindJournal(map.id, robot_id, state->robot(robot_id)->last_seq));
    v1::KeyframeResult last;
    if (!entry || !last.ParseFromString(entry->response)) {
      return absl::DataLossError(absl::StrFormat(
          "map \"%s\": the last ack of robot \"%s\" is missing or corrupt", map.name, robot_id));
    }
    state->SetPlannerState(robot_id, PlannerStateFromProto(last.navigation()));
    navigation[robot_id] = last.navigation();
  }
  // Inputs that restorations forced to "no loop closure" stay forced in
  // every later replay.
  ForcedInputs forced;
  LM_ASSIGN_OR_RETURN(std::vector<RestorationRecord> restorations, store->ListRestorations(map.id));
  for (const RestorationRecord& restoration : restorations) {
    forced.Insert(restoration.forced_robot_id, restoration.forced_seq,
                  absl::StrFormat("closure %d was invalidated (%s)", restoration.closure.value(),
                                  restoration.reason));
  }
  // A closure pending at the last stop gets its restoration point back.
  RestorationPoints points;
  for (const std::string& robot_id : state->robot_ids()) {
    PlannerState planner = state->robot(robot_id)->planner;
    if (!planner.validation) continue;
    LM_ASSIGN_OR_RETURN(RestorationPoint point,
                        LoadRestorationPoint(*store, map, *state, planner.validation->restore_to));
    planner.validation->pre_commit_edges = point.edge_count;
    state->SetPlannerState(robot_id, planner);
    points[planner.validation->closure] = std::move(point);
  }
  auto session =
      std::unique_ptr<MapSession>(new MapSession(store, map, options, clock, std::move(state)));
  session->forced_ = std::move(forced);
  session->restoration_points_ = std::move(points);
  {
    std::lock_guard<std::mutex> lock(session->mu_);
    session->navigation_ = std::move(navigation);
  }
  return session;
}

MapSession::MapSession(MapStore* store, MapRecord map, MapSessionOptions options,
                       const Clock* clock, std::unique_ptr<MapState> state)
    : store_(store),
      map_(std::move(map)),
      options_(std::move(options)),
      clock_(clock),
      state_(std::move(state)) {
  summary_.node_count = static_cast<int64_t>(state_->node_count());
  summary_.head_version = state_->head().valid() ? state_->head().value() : 0;
  summary_.closure_count = static_cast<int64_t>(state_->closures().size());
  writer_ = std::thread([this] { Run(); });
}

MapSession::~MapSession() { Close(); }

void MapSession::Close() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    closing_ = true;
  }
  cv_.notify_all();
  if (writer_.joinable()) writer_.join();
}

void MapSession::Submit(PreparedKeyframe keyframe, std::string input_bytes, Done done) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (!closing_) {
      queue_.push_back({std::move(keyframe), std::move(input_bytes), std::move(done)});
      cv_.notify_one();
      return;
    }
  }
  done(absl::UnavailableError(absl::StrFormat("map \"%s\" is closing", map_.name)));
}

MapSummary MapSession::summary() const {
  std::lock_guard<std::mutex> lock(mu_);
  return summary_;
}

void MapSession::Run() {
  std::vector<Item> items;
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(mu_);
      cv_.wait(lock, [&] { return closing_ || !queue_.empty(); });
      if (queue_.empty()) return;  // Closing and drained.
      const size_t n = std::min(queue_.size(), static_cast<size_t>(options_.max_batch));
      for (size_t i = 0; i < n; ++i) {
        items.push_back(std::move(queue_.front()));
        queue_.pop_front();
      }
    }
    // Operator actions run between keyframe batches, in queue order.
    size_t begin = 0;
    for (size_t i = 0; i <= items.size(); ++i) {
      if (i < items.size() && !items[i].action) continue;
      std::vector<Item> keyframes(std::make_move_iterator(items.begin() + begin),
                                  std::make_move_iterator(items.begin() + i));
      if (!keyframes.empty()) ProcessBatch(keyframes);
      if (i < items.size()) items[i].action();
      begin = i + 1;
    }
    items.clear();
  }
}

absl::StatusOr<v1::NavigationTarget> MapSession::navigation(const std::string& robot_id) const {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = navigation_.find(robot_id);
  if (it == navigation_.end()) {
    return absl::NotFoundError(
        absl::StrFormat("robot \"%s\" has sent no keyframe to map \"%s\"", robot_id, map_.name));
  }
  return it->second;
}

absl::StatusOr<v1::KeyframeResult> MapSession::AnswerRepeat(
    const KeyframeInput& input, const std::vector<JournaledEdit>& batch) {
  std::optional<std::string> response;
  for (const JournaledEdit& pending : batch) {
    if (pending.journal.robot_id == input.robot_id && pending.journal.seq == input.seq) {
      response = pending.journal.response;
    }
  }
  if (!response) {
    LM_ASSIGN_OR_RETURN(std::optional<JournalEntry> entry,
                        store_->FindJournal(map_.id, input.robot_id, input.seq));
    if (entry) response = entry->response;
  }
  if (!response) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "keyframe %d of robot \"%s\" in map \"%s\": seq is out of order (last acked %d)", input.seq,
        input.robot_id, map_.name, state_->robot(input.robot_id)->last_seq));
  }
  v1::KeyframeResult result;
  if (!result.ParseFromString(*response)) {
    return absl::DataLossError(
        absl::StrFormat("map \"%s\": stored ack of keyframe %d of robot \"%s\" does not parse",
                        map_.name, input.seq, input.robot_id));
  }
  result.set_duplicate(true);
  return result;
}

void MapSession::CommitBatch(std::vector<JournaledEdit>& batch,
                             std::vector<absl::StatusOr<v1::KeyframeResult>>& results,
                             std::vector<size_t>& depends_on_commit) {
  if (!batch.empty() && latched_.ok()) {
    const absl::Status status = store_->Commit(map_.id, batch);
    if (!status.ok()) {
      latched_ = absl::UnavailableError(absl::StrFormat(
          "map \"%s\" is read-only after a failed commit (%s); restart loopmapd to reopen it",
          map_.name, status.ToString()));
    }
  }
  if (!latched_.ok()) {
    for (size_t i : depends_on_commit) results[i] = latched_;
  }
  batch.clear();
  depends_on_commit.clear();
}

void MapSession::PublishSummary() {
  std::lock_guard<std::mutex> lock(mu_);
  if (latched_.ok()) {
    for (auto& [robot_id, navigation] : pending_navigation_) navigation_[robot_id] = navigation;
    summary_.node_count = static_cast<int64_t>(state_->node_count());
    summary_.head_version = state_->head().valid() ? state_->head().value() : 0;
    summary_.closure_count = static_cast<int64_t>(state_->closures().size());
  } else {
    summary_.latched = true;
  }
  pending_navigation_.clear();
}

absl::StatusOr<std::optional<v1::KeyframeResult>> MapSession::Restore(
    ClosureId closure, const std::string& actor, const std::string& reason,
    const PreparedKeyframe* trigger, std::string trigger_bytes) {
  const RestorationContext context{store_, &map_, &options_.engine, clock_->NowMicros()};
  const RestorationRequest request{closure, actor, reason, trigger, std::move(trigger_bytes)};
  absl::StatusOr<RestorationOutcome> outcome =
      RestoreAndReplay(*state_, restoration_points_, forced_, context, request);
  absl::Status status = outcome.ok()
                            ? InjectFault(options_.faults, FaultPoint::kRestorationComputed)
                            : outcome.status();
  if (status.ok()) status = store_->Commit(map_.id, outcome->batch);
  if (!status.ok()) {
    // Memory is rewound and replayed but the disk is not: refuse writes.
    latched_ = absl::UnavailableError(absl::StrFormat(
        "map \"%s\" is read-only after a failed restoration (%s); restart loopmapd to reopen it",
        map_.name, status.ToString()));
    return latched_;
  }
  for (const v1::KeyframeResult& result : outcome->results) {
    const NodeRecord& node = state_->node(NodeId(result.node_id()));
    pending_navigation_[node.robot_id] = result.navigation();
  }
  return std::move(outcome->trigger_result);
}

void MapSession::ProcessBatch(std::vector<Item>& items) {
  std::vector<absl::StatusOr<v1::KeyframeResult>> results;
  results.reserve(items.size());
  std::vector<JournaledEdit> batch;
  // Items whose answer depends on this batch being durable: its own edits and
  // repeats of them.
  std::vector<size_t> depends_on_commit;

  for (size_t i = 0; i < items.size(); ++i) {
    PreparedKeyframe& keyframe = items[i].keyframe;
    const KeyframeInput& input = keyframe.input;
    if (!latched_.ok()) {
      results.push_back(latched_);
      continue;
    }
    const RobotTrack* track = state_->robot(input.robot_id);
    if (track != nullptr && input.seq <= track->last_seq) {
      results.push_back(AnswerRepeat(input, batch));
      depends_on_commit.push_back(i);
      continue;
    }
    absl::StatusOr<ComputedEdit> computed =
        ComputeKeyframeEdit(*state_, keyframe, options_.engine, clock_->NowMicros(),
                            forced_.Find(input.robot_id, input.seq));
    if (!computed.ok()) {
      results.push_back(computed.status());
      continue;
    }
    if (computed->invalidation) {
      // The restoration replays from the journal: what came before this
      // keyframe is committed first, then restoration + replay + this
      // keyframe commit as one transaction.
      CommitBatch(batch, results, depends_on_commit);
      if (!latched_.ok()) {
        results.push_back(latched_);
        continue;
      }
      absl::StatusOr<std::optional<v1::KeyframeResult>> restored =
          Restore(computed->invalidation->closure, "validator", computed->invalidation->reason,
                  &keyframe, std::move(items[i].input_bytes));
      if (!restored.ok()) {
        results.push_back(restored.status());
      } else {
        results.push_back(**std::move(restored));
      }
      continue;
    }
    v1::KeyframeResult result =
        ApplyComputedKeyframe(*state_, *computed, keyframe, options_.engine, restoration_points_);
    if (auto it = pending_revocations_.find(input.robot_id); it != pending_revocations_.end()) {
      *result.mutable_revocation() = std::move(it->second);
      pending_revocations_.erase(it);
    }
    pending_navigation_[input.robot_id] = result.navigation();
    JournaledEdit journaled;
    journaled.journal = {input.robot_id, input.seq, input.stamp, std::move(items[i].input_bytes),
                         result.SerializeAsString()};
    journaled.edit = std::move(computed->edit);
    batch.push_back(std::move(journaled));
    depends_on_commit.push_back(i);
    results.push_back(std::move(result));
  }
  CommitBatch(batch, results, depends_on_commit);
  PublishSummary();
  for (size_t i = 0; i < items.size(); ++i) items[i].done(std::move(results[i]));
}

absl::StatusOr<RollbackReport> MapSession::Rollback(ClosureId closure, bool dry_run,
                                                    const std::string& operator_id,
                                                    const std::string& reason) {
  auto promise = std::make_shared<std::promise<absl::StatusOr<RollbackReport>>>();
  std::future<absl::StatusOr<RollbackReport>> future = promise->get_future();
  Item item;
  item.action = [this, promise, closure, dry_run, operator_id, reason] {
    promise->set_value(RollbackOnWriter(closure, dry_run, operator_id, reason));
  };
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (closing_)
      return absl::UnavailableError(absl::StrFormat("map \"%s\" is closing", map_.name));
    queue_.push_back(std::move(item));
  }
  cv_.notify_one();
  return future.get();
}

absl::StatusOr<RollbackReport> MapSession::RollbackOnWriter(ClosureId closure, bool dry_run,
                                                            const std::string& operator_id,
                                                            const std::string& reason) {
  if (!latched_.ok()) return latched_;
  const ClosureRecord* record = state_->closure(closure);
  if (record == nullptr) {
    return absl::NotFoundError(
        absl::StrFormat("closure %d not found in map \"%s\"", closure.value(), map_.name));
  }
  if (record->state != ClosureState::kAccepted && record->state != ClosureState::kPending) {
    return absl::FailedPreconditionError(
        absl::StrFormat("closure %d of map \"%s\" is %s: only a pending or accepted closure can "
                        "be rolled back",
                        closure.value(), map_.name, ClosureStateName(record->state)));
  }
  RestorationPoints points = restoration_points_;  // Cheap: pending closures only.
  if (!points.contains(closure)) {
    // An accepted closure: its restoration point is the version before it.
    LM_ASSIGN_OR_RETURN(std::vector<VersionRecord> versions, store_->ListVersions(map_.id));
    VersionId parent;
    for (const VersionRecord& version : versions) {
      if (version.id == record->created_version) parent = version.parent;
    }
    if (!parent.valid()) {
      return absl::FailedPreconditionError(
          absl::StrFormat("closure %d of map \"%s\" was made by the map's first version",
                          closure.value(), map_.name));
    }
    LM_ASSIGN_OR_RETURN(points[closure], LoadRestorationPoint(*store_, map_, *state_, parent));
  }
  const std::vector<GraphNode> before = state_->graph().nodes;
  const std::string actor = "operator:" + (operator_id.empty() ? "unknown" : operator_id);
  const std::string why = reason.empty() ? "operator rollback" : reason;
  RollbackReport report;
  report.dry_run = dry_run;
  const RestorationContext context{store_, &map_, &options_.engine, clock_->NowMicros()};
  const RestorationRequest request{closure, actor, why, nullptr, ""};
  if (dry_run) {
    // The same work on copies: exactly what would change, and nothing does.
    MapState copy = *state_;
    ForcedInputs forced = forced_;
    LM_ASSIGN_OR_RETURN(RestorationOutcome outcome,
                        RestoreAndReplay(copy, points, forced, context, request));
    report.restoration = std::move(outcome.record);
    report.moved = DiffNodePoses(before, copy.graph().nodes, 1e-3);
    return report;
  }
  restoration_points_ = std::move(points);
  absl::StatusOr<std::optional<v1::KeyframeResult>> restored =
      Restore(closure, actor, why, nullptr, "");
  if (!restored.ok()) return restored.status();
  LM_ASSIGN_OR_RETURN(std::vector<RestorationRecord> restorations,
                      store_->ListRestorations(map_.id));
  if (!restorations.empty()) report.restoration = restorations.back();
  report.moved = DiffNodePoses(before, state_->graph().nodes, 1e-3);
  // Each robot learns of it with its next ack.
  v1::Revocation revocation;
  for (const ClosureStateChange& change : report.restoration.revocations) {
    revocation.add_revoked_closures(change.closure.value());
  }
  revocation.set_restored_version(report.restoration.restored_version.value());
  revocation.set_new_head(report.restoration.new_head.value());
  revocation.set_replayed_inputs(report.restoration.replayed_inputs);
  revocation.set_reason(why);
  for (const std::string& robot_id : state_->robot_ids())
    pending_revocations_[robot_id] = revocation;
  PublishSummary();
  return report;
}

}  // namespace loopmap
