#include "server/map_session.h"

#include <cmath>
#include <future>
#include <utility>

#include "absl/strings/str_format.h"
#include "base/status_macros.h"
#include "core/engine/map_rebuild.h"
#include "server/proto_convert.h"

namespace loopmap {

namespace {

MapSummary Summarize(const MapState& state) {
  MapSummary summary;
  summary.node_count = static_cast<int64_t>(state.node_count());
  summary.head_version = state.head().valid() ? state.head().value() : 0;
  summary.closure_count = static_cast<int64_t>(state.closures().size());
  for (const ClosureRecord& closure : state.closures()) {
    ++summary.closures_by_state[static_cast<int>(closure.state)];
  }
  return summary;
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
  StoredMap stored{loaded.map.id,
                   loaded.map.name,
                   loaded.head,
                   loaded.last_version,
                   std::move(loaded.nodes),
                   {},
                   std::move(loaded.descriptors),
                   std::move(loaded.closures),
                   {},
                   {}};
  stored.edges.reserve(loaded.edges.size());
  for (const StoredEdge& edge : loaded.edges) stored.edges.push_back(edge.edge);
  LM_ASSIGN_OR_RETURN(stored.restorations, store->ListRestorations(map.id));
  LM_ASSIGN_OR_RETURN(stored.approvals, store->ListApprovals(map.id));
  StoreHistory history(*store, map, options.engine);
  LM_ASSIGN_OR_RETURN(std::unique_ptr<MapEngine> engine,
                      RebuildMapEngine(std::move(stored), options.engine, history));
  // Each robot is answered the navigation its last ack carried.
  absl::flat_hash_map<std::string, v1::NavigationTarget> navigation;
  for (const std::string& robot_id : engine->state().robot_ids()) {
    LM_ASSIGN_OR_RETURN(
        std::optional<JournalEntry> entry,
        store->FindJournal(map.id, robot_id, engine->state().robot(robot_id)->last_seq));
    v1::KeyframeResult last;
    if (!entry || !last.ParseFromString(entry->response)) {
      return absl::DataLossError(absl::StrFormat(
          "map \"%s\": the last ack of robot \"%s\" is missing or corrupt", map.name, robot_id));
    }
    navigation[robot_id] = last.navigation();
  }
  auto session =
      std::unique_ptr<MapSession>(new MapSession(store, map, options, clock, std::move(engine)));
  {
    std::lock_guard<std::mutex> lock(session->mu_);
    session->navigation_ = std::move(navigation);
  }
  return session;
}

MapSession::MapSession(MapStore* store, MapRecord map, MapSessionOptions options,
                       const Clock* clock, std::unique_ptr<MapEngine> engine)
    : store_(store),
      map_(std::move(map)),
      options_(std::move(options)),
      clock_(clock),
      engine_(std::move(engine)) {
  const MapState& state = engine_->state();
  summary_ = Summarize(state);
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
      queue_.push_back({std::move(keyframe), std::move(input_bytes), std::move(done), {}});
      cv_.notify_one();
      return;
    }
  }
  done(absl::UnavailableError(absl::StrFormat("map \"%s\" is closing", map_.name)));
}

MapSummary MapSession::summary() const {
  std::lock_guard<std::mutex> lock(mu_);
  MapSummary summary = summary_;
  summary.commits = commits_.load();
  return summary;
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
        input.robot_id, map_.name, engine_->state().robot(input.robot_id)->last_seq));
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
    if (status.ok()) ++commits_;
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
    const MapState& state = engine_->state();
    summary_ = Summarize(state);
  } else {
    summary_.latched = true;
  }
  pending_navigation_.clear();
}

absl::StatusOr<std::optional<v1::KeyframeResult>> MapSession::CommitRestoration(
    const RestorationRecord& record, std::vector<ReplayedStep>& steps, std::string trigger_bytes,
    StoreHistory& history) {
  // One transaction: the restoration record alone, then every replayed step
  // (a journaled input gets its new ack; the trigger is a new journal row).
  std::vector<JournaledEdit> batch;
  std::vector<v1::KeyframeResult> acks;
  batch.emplace_back().restoration = record;
  bool has_trigger = false;
  for (ReplayedStep& step : steps) {
    acks.push_back(ToProto(step.outcome));
    if (step.trigger) {
      *acks.back().mutable_revocation() = ToProto(record);
      has_trigger = true;
    }
    JournaledEdit& journaled = batch.emplace_back();
    journaled.journal = {
        step.robot_id,
        step.seq,
        step.stamp,
        step.trigger ? std::move(trigger_bytes) : history.TakeInputBytes(step.robot_id, step.seq),
        acks.back().SerializeAsString(),
        step.outcome.navigation.state};
    journaled.edit = std::move(step.outcome.edit);
    journaled.replay = !step.trigger;
  }
  absl::Status status = InjectFault(options_.faults, FaultPoint::kRestorationComputed);
  if (status.ok()) status = store_->Commit(map_.id, batch);
  if (status.ok()) ++commits_;
  // Memory is rewound and replayed but the disk is not: refuse writes.
  if (!status.ok()) return LatchFailedRestoration(status);
  for (const v1::KeyframeResult& ack : acks) {
    const NodeRecord& node = engine_->state().node(NodeId(ack.node_id()));
    pending_navigation_[node.robot_id] = ack.navigation();
  }
  if (!has_trigger) return std::nullopt;
  return std::move(acks.back());
}

absl::Status MapSession::LatchFailedRestoration(const absl::Status& status) {
  latched_ = absl::UnavailableError(absl::StrFormat(
      "map \"%s\" is read-only after a failed restoration (%s); restart loopmapd to reopen it",
      map_.name, status.ToString()));
  return latched_;
}

void MapSession::ProcessBatch(std::vector<Item>& items) {
  std::vector<absl::StatusOr<v1::KeyframeResult>> results;
  results.reserve(items.size());
  std::vector<JournaledEdit> batch;
  // Items whose answer depends on this batch being durable: its own edits and
  // repeats of them.
  std::vector<size_t> depends_on_commit;
  StoreHistory history(*store_, map_, options_.engine);

  for (size_t i = 0; i < items.size(); ++i) {
    PreparedKeyframe& keyframe = items[i].keyframe;
    const KeyframeInput& input = keyframe.input;
    if (!latched_.ok()) {
      results.push_back(latched_);
      continue;
    }
    const RobotTrack* track = engine_->state().robot(input.robot_id);
    if (track != nullptr && input.seq <= track->last_seq) {
      results.push_back(AnswerRepeat(input, batch));
      depends_on_commit.push_back(i);
      continue;
    }
    history.SetUncommitted(&batch);
    absl::StatusOr<InputOutcome> outcome = engine_->Process(keyframe, clock_->NowMicros(), history);
    if (!outcome.ok()) {
      results.push_back(engine_->usable() ? outcome.status()
                                          : LatchFailedRestoration(outcome.status()));
      continue;
    }
    if (outcome->restoration) {
      // The inputs before this keyframe are committed first, then
      // restoration + replay + this keyframe as one transaction.
      CommitBatch(batch, results, depends_on_commit);
      if (!latched_.ok()) {
        results.push_back(latched_);
        continue;
      }
      absl::StatusOr<std::optional<v1::KeyframeResult>> restored = CommitRestoration(
          *outcome->restoration, outcome->steps, std::move(items[i].input_bytes), history);
      if (!restored.ok()) {
        results.push_back(restored.status());
      } else {
        results.push_back(**std::move(restored));
      }
      continue;
    }
    KeyframeOutcome& step = outcome->steps.back().outcome;
    v1::KeyframeResult result = ToProto(step);
    if (auto it = pending_revocations_.find(input.robot_id); it != pending_revocations_.end()) {
      *result.mutable_revocation() = std::move(it->second);
      pending_revocations_.erase(it);
    }
    pending_navigation_[input.robot_id] = result.navigation();
    JournaledEdit journaled;
    journaled.journal = {input.robot_id,
                         input.seq,
                         input.stamp,
                         std::move(items[i].input_bytes),
                         result.SerializeAsString(),
                         step.navigation.state};
    journaled.edit = std::move(step.edit);
    batch.push_back(std::move(journaled));
    depends_on_commit.push_back(i);
    results.push_back(std::move(result));
  }
  CommitBatch(batch, results, depends_on_commit);
  PublishSummary();
  for (size_t i = 0; i < items.size(); ++i) items[i].done(std::move(results[i]));
}

template <typename T>
absl::StatusOr<T> MapSession::RunOnWriter(std::function<absl::StatusOr<T>()> action) {
  auto promise = std::make_shared<std::promise<absl::StatusOr<T>>>();
  std::future<absl::StatusOr<T>> future = promise->get_future();
  Item item;
  item.action = [promise, action = std::move(action)] { promise->set_value(action()); };
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (closing_)
      return absl::UnavailableError(absl::StrFormat("map \"%s\" is closing", map_.name));
    queue_.push_back(std::move(item));
  }
  cv_.notify_one();
  return future.get();
}

absl::StatusOr<RollbackReport> MapSession::Rollback(ClosureId closure, bool dry_run,
                                                    const std::string& operator_id,
                                                    const std::string& reason) {
  return RunOnWriter<RollbackReport>(
      [&] { return RollbackOnWriter(closure, dry_run, operator_id, reason); });
}

absl::StatusOr<ApprovalReport> MapSession::Approve(ClosureId closure, bool dry_run,
                                                   const std::string& operator_id,
                                                   const std::string& reason) {
  return RunOnWriter<ApprovalReport>(
      [&] { return ApproveOnWriter(closure, dry_run, operator_id, reason); });
}

absl::StatusOr<RollbackReport> MapSession::RollbackOnWriter(ClosureId closure, bool dry_run,
                                                            const std::string& operator_id,
                                                            const std::string& reason) {
  if (!latched_.ok()) return latched_;
  const std::string actor = "operator:" + (operator_id.empty() ? "unknown" : operator_id);
  const std::string why = reason.empty() ? "operator rollback" : reason;
  StoreHistory history(*store_, map_, options_.engine);
  absl::StatusOr<RollbackOutcome> outcome =
      engine_->Rollback(closure, actor, why, dry_run, clock_->NowMicros(), history);
  if (!outcome.ok()) {
    return engine_->usable() ? outcome.status() : LatchFailedRestoration(outcome.status());
  }
  RollbackReport report;
  report.dry_run = dry_run;
  report.moved = std::move(outcome->moved);
  if (dry_run) {
    report.restoration = std::move(outcome->restoration.record);
    return report;
  }
  LM_RETURN_IF_ERROR(
      CommitRestoration(outcome->restoration.record, outcome->restoration.steps, "", history)
          .status());
  LM_ASSIGN_OR_RETURN(std::vector<RestorationRecord> restorations,
                      store_->ListRestorations(map_.id));
  if (!restorations.empty()) report.restoration = restorations.back();
  // Each robot learns of it with its next ack.
  v1::Revocation revocation = ToProto(report.restoration);
  revocation.set_reason(why);
  for (const std::string& robot_id : engine_->state().robot_ids()) {
    pending_revocations_[robot_id] = revocation;
  }
  PublishSummary();
  return report;
}

absl::StatusOr<ApprovalReport> MapSession::ApproveOnWriter(ClosureId closure, bool dry_run,
                                                           const std::string& operator_id,
                                                           const std::string& reason) {
  if (!latched_.ok()) return latched_;
  const std::string actor = "operator:" + (operator_id.empty() ? "unknown" : operator_id);
  const std::string why = reason.empty() ? "operator approval" : reason;
  LM_ASSIGN_OR_RETURN(ApprovalOutcome outcome,
                      engine_->Approve(closure, actor, why, dry_run, clock_->NowMicros()));
  ApprovalReport report{dry_run, outcome.record, outcome.released_robot};
  if (dry_run) return report;
  std::vector<JournaledEdit> batch(1);
  batch[0].edit = std::move(outcome.edit);
  batch[0].approval = outcome.record;
  absl::Status status = store_->Commit(map_.id, batch);
  if (!status.ok()) {
    // Memory already holds the approval and the disk does not.
    latched_ = absl::UnavailableError(absl::StrFormat(
        "map \"%s\" is read-only after a failed approval commit (%s); restart loopmapd to "
        "reopen it",
        map_.name, status.ToString()));
    return latched_;
  }
  ++commits_;
  PublishSummary();
  return report;
}

}  // namespace loopmap
