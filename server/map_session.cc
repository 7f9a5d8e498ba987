#include "server/map_session.h"

#include <cmath>
#include <utility>

#include "absl/strings/str_format.h"
#include "base/status_macros.h"
#include "core/appearance/haar_signature.h"
#include "core/engine/keyframe_processor.h"
#include "core/engine/scan_codec.h"
#include "core/verification/feature_codec.h"
#include "server/proto_convert.h"

namespace loopmap {
namespace {

absl::StatusOr<std::unique_ptr<MapState>> BuildState(const LoadedMap& loaded,
                                                     const EngineOptions& options) {
  auto state =
      std::make_unique<MapState>(loaded.map.id, loaded.map.name, options.haar.weight_set);
  // Descriptors arrive grouped by node; index them once.
  std::vector<NodeDescriptors> descriptors(loaded.nodes.size());
  for (const DescriptorRecord& descriptor : loaded.descriptors) {
    const size_t node = static_cast<size_t>(descriptor.node.value());
    if (node >= loaded.nodes.size()) {
      return absl::DataLossError(absl::StrFormat("map \"%s\": descriptor for unknown node %d",
                                                 loaded.map.name, node));
    }
    if (descriptor.kind == "haar") {
      LM_ASSIGN_OR_RETURN(descriptors[node].signature, DecodeHaarSignature(descriptor.data));
    } else if (descriptor.kind == "orb") {
      LM_ASSIGN_OR_RETURN(descriptors[node].features, DecodeFeatures(descriptor.data));
    } else if (descriptor.kind == "bow") {
      descriptors[node].bag_of_words = true;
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
      return absl::DataLossError(absl::StrFormat("map \"%s\": node ids are not dense at %d",
                                                 loaded.map.name, i));
    }
    state->RestoreNode(loaded.nodes[i], std::move(descriptors[i]));
  }
  for (const StoredEdge& edge : loaded.edges) state->RestoreEdge(edge.edge);
  for (const ClosureRecord& closure : loaded.closures) state->RestoreClosure(closure);
  state->RestoreHead(loaded.head);
  return state;
}

}  // namespace

absl::Status MapSessionOptions::Validate() const {
  LM_RETURN_IF_ERROR(engine.Validate());
  if (max_batch < 1) return absl::InvalidArgumentError("session.max_batch must be >= 1");
  return absl::OkStatus();
}

absl::StatusOr<std::unique_ptr<MapSession>> MapSession::Open(MapStore* store,
                                                             const MapRecord& map,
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
  auto session = std::unique_ptr<MapSession>(
      new MapSession(store, map, options, clock, std::move(state)));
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
    ProcessBatch(items);
    items.clear();
  }
}

v1::NavigationTarget MapSession::Plan(const KeyframeEdit& edit, const KeyframeInput& input) {
  const PlannerInput planner_input{
      state_->graph(), edit.node.id,
      edit.odometry_edge ? std::hypot(edit.odometry_edge->T_from_to.x, edit.odometry_edge->T_from_to.y)
                         : 0.0,
      edit.closure && edit.closure->state == ClosureState::kAccepted
          ? std::optional<NodeId>(edit.closure->matched)
          : std::nullopt,
      input.frontier_headings};
  const PlannerDecision decision =
      PlanNextStep(state_->robot(input.robot_id)->planner, planner_input, options_.engine.planner);
  state_->SetPlannerState(input.robot_id, decision.state);
  v1::NavigationTarget navigation = ToProto(decision);
  pending_navigation_[input.robot_id] = navigation;
  return navigation;
}

absl::StatusOr<v1::NavigationTarget> MapSession::navigation(const std::string& robot_id) const {
  std::lock_guard<std::mutex> lock(mu_);
  auto it = navigation_.find(robot_id);
  if (it == navigation_.end()) {
    return absl::NotFoundError(absl::StrFormat("robot \"%s\" has sent no keyframe to map \"%s\"",
                                               robot_id, map_.name));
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
        "keyframe %d of robot \"%s\" in map \"%s\": seq is out of order (last acked %d)",
        input.seq, input.robot_id, map_.name, state_->robot(input.robot_id)->last_seq));
  }
  v1::KeyframeResult result;
  if (!result.ParseFromString(*response)) {
    return absl::DataLossError(absl::StrFormat(
        "map \"%s\": stored ack of keyframe %d of robot \"%s\" does not parse", map_.name,
        input.seq, input.robot_id));
  }
  result.set_duplicate(true);
  return result;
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
        ComputeKeyframeEdit(*state_, keyframe, options_.engine, clock_->NowMicros());
    if (!computed.ok()) {
      results.push_back(computed.status());
      continue;
    }
    KeyframeEdit* edit = &computed->edit;
    // Applied before the commit so the next keyframe of the batch sees it;
    // nothing is acked or published until the commit succeeds.
    state_->Apply(*edit, TakeDescriptors(*computed, keyframe));
    v1::KeyframeResult result = MakeKeyframeResult(*edit, *state_);
    *result.mutable_navigation() = Plan(*edit, input);
    JournaledEdit journaled;
    journaled.journal = {input.robot_id, input.seq, input.stamp, std::move(items[i].input_bytes),
                         result.SerializeAsString()};
    journaled.edit = *std::move(edit);
    batch.push_back(std::move(journaled));
    depends_on_commit.push_back(i);
    results.push_back(std::move(result));
  }

  if (!batch.empty()) {
    const absl::Status status = store_->Commit(map_.id, batch);
    if (!status.ok()) {
      latched_ = absl::UnavailableError(absl::StrFormat(
          "map \"%s\" is read-only after a failed commit (%s); restart loopmapd to reopen it",
          map_.name, status.ToString()));
      for (size_t i : depends_on_commit) results[i] = latched_;
    }
  }
  if (latched_.ok()) {
    std::lock_guard<std::mutex> lock(mu_);
    for (auto& [robot_id, navigation] : pending_navigation_) navigation_[robot_id] = navigation;
    summary_.node_count = static_cast<int64_t>(state_->node_count());
    summary_.head_version = state_->head().valid() ? state_->head().value() : 0;
    summary_.closure_count = static_cast<int64_t>(state_->closures().size());
  } else {
    std::lock_guard<std::mutex> lock(mu_);
    summary_.latched = true;
  }
  pending_navigation_.clear();
  for (size_t i = 0; i < items.size(); ++i) items[i].done(std::move(results[i]));
}

}  // namespace loopmap
