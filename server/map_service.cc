#include "server/map_service.h"

#include <algorithm>
#include <chrono>
#include <thread>

#include "absl/strings/str_format.h"
#include "base/status_macros.h"
#include "core/engine/prepare_keyframe.h"
#include "server/map_options.h"
#include "server/ordered_acks.h"
#include "server/proto_convert.h"
#include "storage/whole_graph_read.h"

namespace loopmap {

grpc::Status ToGrpc(const absl::Status& status) {
  if (status.ok()) return grpc::Status::OK;
  return grpc::Status(static_cast<grpc::StatusCode>(status.code()), std::string(status.message()));
}

namespace {

v1::MapInfo MakeMapInfo(const MapRecord& map, const MapSummary& summary) {
  v1::MapInfo info;
  info.set_name(map.name);
  info.set_created_micros(map.created_micros);
  info.set_node_count(summary.node_count);
  info.set_head_version(summary.head_version);
  info.set_closure_count(summary.closure_count);
  if (absl::StatusOr<v1::MapOptions> options = ParseMapOptions(map.options); options.ok()) {
    *info.mutable_options() = *options;
  }
  return info;
}

}  // namespace

const CallAuthorizer* MapServiceImpl::NoAuth() {
  static const CallAuthorizer* const off = new CallAuthorizer(nullptr, nullptr);
  return off;
}

grpc::Status MapServiceImpl::CreateMap(grpc::ServerContext* context,
                                       const v1::CreateMapRequest* request,
                                       v1::CreateMapResponse* response) {
  if (grpc::Status denied = auth_->Check(*context, Action::kCreateMap, request->name());
      !denied.ok()) {
    return denied;
  }
  if (request->name().empty()) {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "name is empty");
  }
  absl::StatusOr<std::string> options = MapOptionsText(request->options());
  if (!options.ok()) return ToGrpc(options.status());
  absl::StatusOr<MapRecord> map = registry_->store()->CreateMap(request->name(), *options);
  if (!map.ok()) return ToGrpc(map.status());
  *response->mutable_map() = MakeMapInfo(*map, {});
  return grpc::Status::OK;
}

absl::StatusOr<std::vector<std::string>> RevokeTokensOfMap(MapStore& store,
                                                           const CallAuthorizer& auth,
                                                           const std::string& map) {
  LM_RETURN_IF_ERROR(store.GetMap(map).status());
  std::vector<std::string> revoked;
  TokenStore* tokens = auth.tokens();
  if (tokens == nullptr) return revoked;
  LM_ASSIGN_OR_RETURN(std::vector<TokenRecord> all, tokens->ListTokens());
  for (const TokenRecord& token : all) {
    if (token.map_name != map || token.revoked_micros) continue;
    LM_RETURN_IF_ERROR(tokens->RevokeToken(token.name, auth.clock()->NowMicros()));
    revoked.push_back(token.name);
  }
  return revoked;
}

grpc::Status MapServiceImpl::DeleteMap(grpc::ServerContext* context,
                                       const v1::DeleteMapRequest* request,
                                       v1::DeleteMapResponse* response) {
  if (grpc::Status denied = auth_->Check(*context, Action::kDeleteMap, request->name());
      !denied.ok()) {
    return denied;
  }
  if (request->name().empty()) {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "name is empty");
  }
  absl::StatusOr<std::vector<std::string>> revoked =
      RevokeTokensOfMap(*registry_->store(), *auth_, request->name());
  if (!revoked.ok()) return ToGrpc(revoked.status());
  for (const std::string& name : *revoked) response->add_revoked_tokens(name);
  absl::StatusOr<std::pair<MapRecord, MapSummary>> deleted = registry_->Delete(request->name());
  if (!deleted.ok()) return ToGrpc(deleted.status());
  *response->mutable_map() = MakeMapInfo(deleted->first, deleted->second);
  return grpc::Status::OK;
}

grpc::Status MapServiceImpl::ListMaps(grpc::ServerContext* context, const v1::ListMapsRequest*,
                                      v1::ListMapsResponse* response) {
  absl::StatusOr<Principal> caller = auth_->Authorize(*context, Action::kRead, "");
  if (!caller.ok()) return ToGrpc(caller.status());
  absl::StatusOr<std::vector<MapRecord>> maps = registry_->store()->ListMaps();
  if (!maps.ok()) return ToGrpc(maps.status());
  for (const MapRecord& map : *maps) {
    if (!InScope(*caller, map.name)) continue;
    absl::StatusOr<std::shared_ptr<MapSession>> session = registry_->Get(map.name);
    if (absl::IsNotFound(session.status())) continue;  // Deleted meanwhile.
    if (!session.ok()) return ToGrpc(session.status());
    *response->add_maps() = MakeMapInfo(map, (*session)->summary());
  }
  return grpc::Status::OK;
}

grpc::Status MapServiceImpl::StreamKeyframes(
    grpc::ServerContext* context,
    grpc::ServerReaderWriter<v1::KeyframeResult, v1::Keyframe>* stream) {
  // Authenticated once per stream: a token revoked mid-stream stops working
  // at the robot's next connection.
  absl::StatusOr<Principal> caller = auth_->Authenticate(*context);
  if (!caller.ok()) return ToGrpc(caller.status());
  OrderedAcks acks(options_.max_in_flight_per_stream);
  grpc::Status final_status = grpc::Status::OK;
  // Acks are written by their own thread so the reader keeps the writer's
  // batches full instead of waiting one commit per keyframe.
  std::thread writer([&] {
    while (std::optional<OrderedAcks::Result> result = acks.Next()) {
      if (!result->ok()) {
        final_status = ToGrpc(result->status());
        return;
      }
      stream->Write(**result);
    }
  });

  const EngineOptions& engine_options = registry_->options().engine;
  v1::Keyframe keyframe;
  std::shared_ptr<MapSession> session;
  while (!acks.failed() && stream->Read(&keyframe)) {
    const auto received = std::chrono::steady_clock::now();  // The ack latency's start.
    std::shared_ptr<OrderedAcks::Slot> slot = acks.Reserve();
    if (slot == nullptr) break;
    if (session == nullptr || session->map().name != keyframe.map()) {
      if (absl::Status allowed = Authorize(*caller, Action::kStream, keyframe.map());
          !allowed.ok()) {
        acks.Fill(slot,
                  absl::Status(allowed.code(), absl::StrFormat("keyframe %d: %s", keyframe.seq(),
                                                               allowed.message())));
        break;
      }
      absl::StatusOr<std::shared_ptr<MapSession>> found = registry_->Get(keyframe.map());
      if (!found.ok()) {
        acks.Fill(slot, absl::Status(found.status().code(),
                                     absl::StrFormat("keyframe %d: map: %s", keyframe.seq(),
                                                     found.status().message())));
        break;
      }
      session = *std::move(found);
    }
    std::string input_bytes = keyframe.SerializeAsString();
    absl::StatusOr<PreparedKeyframe> prepared =
        PrepareKeyframe(FromProto(keyframe), engine_options);
    if (!prepared.ok()) {
      if (metrics_ != nullptr) metrics_->ObserveRefusedKeyframe(session->map().name);
      acks.Fill(slot, prepared.status());
      break;
    }
    session->Submit(
        *std::move(prepared), std::move(input_bytes),
        [&acks, slot, received, metrics = metrics_,
         map = session->map().name](OrderedAcks::Result result) {
          if (metrics != nullptr && result.ok()) {
            metrics->ObserveAck(
                map,
                std::chrono::duration<double>(std::chrono::steady_clock::now() - received).count());
          } else if (metrics != nullptr) {
            metrics->ObserveRefusedKeyframe(map);
          }
          acks.Fill(slot, std::move(result));
        });
  }
  acks.Finish();
  writer.join();
  if (final_status.ok() && context->IsCancelled()) {
    return grpc::Status(grpc::StatusCode::CANCELLED, "stream cancelled by the client");
  }
  return final_status;
}

grpc::Status MapServiceImpl::GetGraph(grpc::ServerContext* context,
                                      const v1::GetGraphRequest* request,
                                      grpc::ServerWriter<v1::GraphChunk>* writer) {
  if (grpc::Status denied = auth_->Check(*context, Action::kRead, request->map()); !denied.ok()) {
    return denied;
  }
  if (request->version() < 0) {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "version is negative");
  }
  if (request->page_size() < 0) {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "page_size is negative");
  }
  absl::StatusOr<MapRecord> map = registry_->store()->GetMap(request->map());
  if (!map.ok()) return ToGrpc(map.status());
  GraphPageRequest page_request;
  page_request.version = request->version() == 0 ? VersionId() : VersionId(request->version());
  page_request.limit = request->page_size() == 0
                           ? options_.default_graph_page
                           : std::min(request->page_size(), options_.max_graph_page);
  for (;;) {
    absl::StatusOr<GraphPage> page = registry_->store()->ReadGraph(map->id, page_request);
    if (!page.ok()) return ToGrpc(page.status());
    v1::GraphChunk chunk;
    chunk.set_version(page->version.valid() ? page->version.value() : 0);
    for (const NodeRecord& node : page->nodes) *chunk.add_nodes() = ToProto(node);
    for (const StoredEdge& edge : page->edges) *chunk.add_edges() = ToProto(edge.edge);
    if (!writer->Write(chunk)) {
      return grpc::Status(grpc::StatusCode::CANCELLED, "client went away");
    }
    if (!page->more_nodes && !page->more_edges) return grpc::Status::OK;
    // Pin the version read first so every page shows the same graph.
    page_request.version = page->version;
    if (!page->nodes.empty()) page_request.after_node = page->nodes.back().id;
    if (!page->edges.empty()) page_request.after_edge = page->edges.back().edge_id;
  }
}

grpc::Status MapServiceImpl::ListVersions(grpc::ServerContext* context,
                                          const v1::ListVersionsRequest* request,
                                          v1::ListVersionsResponse* response) {
  if (grpc::Status denied = auth_->Check(*context, Action::kRead, request->map()); !denied.ok()) {
    return denied;
  }
  absl::StatusOr<MapRecord> map = registry_->store()->GetMap(request->map());
  if (!map.ok()) return ToGrpc(map.status());
  absl::StatusOr<std::vector<VersionRecord>> versions = registry_->store()->ListVersions(map->id);
  if (!versions.ok()) return ToGrpc(versions.status());
  for (const VersionRecord& version : *versions) *response->add_versions() = ToProto(version);
  return grpc::Status::OK;
}

namespace {

// Each node's robot (by node id), to name the robots of closures.
absl::StatusOr<std::vector<std::string>> RobotsOfNodes(MapStore& store, MapId map) {
  LM_ASSIGN_OR_RETURN(GraphPage graph,
                      ReadWholeGraph(store, map, VersionId(), {.with_edges = false}));
  std::vector<std::string> robots;
  for (const NodeRecord& node : graph.nodes) {
    const size_t id = static_cast<size_t>(node.id.value());
    if (robots.size() <= id) robots.resize(id + 1);
    robots[id] = node.robot_id;
  }
  return robots;
}

v1::Closure ToProtoWithRobots(const ClosureRecord& closure,
                              const std::vector<std::string>& robots) {
  v1::Closure out = ToProto(closure);
  auto robot = [&](NodeId node) {
    const size_t id = static_cast<size_t>(node.value());
    return node.valid() && id < robots.size() ? robots[id] : std::string();
  };
  out.set_query_robot(robot(closure.query));
  out.set_matched_robot(robot(closure.matched));
  return out;
}

}  // namespace

grpc::Status MapServiceImpl::ListClosures(grpc::ServerContext* context,
                                          const v1::ListClosuresRequest* request,
                                          v1::ListClosuresResponse* response) {
  if (grpc::Status denied = auth_->Check(*context, Action::kRead, request->map()); !denied.ok()) {
    return denied;
  }
  absl::StatusOr<MapRecord> map = registry_->store()->GetMap(request->map());
  if (!map.ok()) return ToGrpc(map.status());
  absl::StatusOr<std::vector<ClosureRecord>> closures = registry_->store()->ListClosures(map->id);
  if (!closures.ok()) return ToGrpc(closures.status());
  absl::StatusOr<std::vector<std::string>> robots = RobotsOfNodes(*registry_->store(), map->id);
  if (!robots.ok()) return ToGrpc(robots.status());
  for (const ClosureRecord& closure : *closures) {
    *response->add_closures() = ToProtoWithRobots(closure, *robots);
  }
  return grpc::Status::OK;
}

grpc::Status MapServiceImpl::GetClosure(grpc::ServerContext* context,
                                        const v1::GetClosureRequest* request,
                                        v1::GetClosureResponse* response) {
  if (grpc::Status denied = auth_->Check(*context, Action::kRead, request->map()); !denied.ok()) {
    return denied;
  }
  absl::StatusOr<MapRecord> map = registry_->store()->GetMap(request->map());
  if (!map.ok()) return ToGrpc(map.status());
  absl::StatusOr<ClosureDetail> detail =
      registry_->store()->GetClosure(map->id, ClosureId(request->closure_id()));
  if (!detail.ok()) return ToGrpc(detail.status());
  absl::StatusOr<std::vector<std::string>> robots = RobotsOfNodes(*registry_->store(), map->id);
  if (!robots.ok()) return ToGrpc(robots.status());
  *response->mutable_closure() = ToProtoWithRobots(detail->closure, *robots);
  for (const CandidateAudit& audit : detail->audit) *response->add_audit() = ToProto(audit);
  for (const ClosureTransition& transition : detail->transitions) {
    v1::ClosureTransition* out = response->add_transitions();
    if (transition.from) out->set_from(static_cast<v1::ClosureState>(*transition.from));
    out->set_to(static_cast<v1::ClosureState>(transition.to));
    out->set_version(transition.version.valid() ? transition.version.value() : 0);
    out->set_actor(transition.actor);
    out->set_reason(transition.reason);
    out->set_at_micros(transition.at_micros);
  }
  return grpc::Status::OK;
}

grpc::Status MapServiceImpl::GetNavigationTarget(grpc::ServerContext* context,
                                                 const v1::GetNavigationTargetRequest* request,
                                                 v1::GetNavigationTargetResponse* response) {
  if (grpc::Status denied = auth_->Check(*context, Action::kRead, request->map()); !denied.ok()) {
    return denied;
  }
  if (request->robot_id().empty()) {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "robot_id is empty");
  }
  absl::StatusOr<std::shared_ptr<MapSession>> session = registry_->Get(request->map());
  if (!session.ok()) return ToGrpc(session.status());
  absl::StatusOr<v1::NavigationTarget> navigation = (*session)->navigation(request->robot_id());
  if (!navigation.ok()) return ToGrpc(navigation.status());
  *response->mutable_navigation() = *std::move(navigation);
  return grpc::Status::OK;
}

absl::StatusOr<std::string> MapServiceImpl::DecidingOperator(grpc::ServerContext& context,
                                                             const std::string& map,
                                                             const std::string& operator_id,
                                                             int64_t closure_id) {
  LM_ASSIGN_OR_RETURN(Principal caller, auth_->Authorize(context, Action::kDecide, map));
  // With auth on the actor is the token's name: nobody decides in another's.
  std::string actor = operator_id;
  if (auth_->enabled()) {
    if (!actor.empty() && actor != caller.name) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "operator_id \"%s\" is not the token's name \"%s\": with auth on the token names "
          "the operator",
          actor, caller.name));
    }
    actor = caller.name;
  }
  if (closure_id <= 0) return absl::InvalidArgumentError("closure_id must be > 0");
  return actor;
}

grpc::Status MapServiceImpl::Rollback(grpc::ServerContext* context,
                                      const v1::RollbackRequest* request,
                                      v1::RollbackResponse* response) {
  absl::StatusOr<std::string> actor =
      DecidingOperator(*context, request->map(), request->operator_id(), request->closure_id());
  if (!actor.ok()) return ToGrpc(actor.status());
  absl::StatusOr<std::shared_ptr<MapSession>> session = registry_->Get(request->map());
  if (!session.ok()) return ToGrpc(session.status());
  absl::StatusOr<RollbackReport> report = (*session)->Rollback(
      ClosureId(request->closure_id()), request->dry_run(), *actor, request->reason());
  if (!report.ok()) return ToGrpc(report.status());
  response->set_dry_run(report->dry_run);
  for (const ClosureStateChange& change : report->restoration.revocations) {
    response->add_revoked_closures(change.closure.value());
  }
  response->set_restored_version(report->restoration.restored_version.value());
  response->set_new_head(report->restoration.new_head.value());
  response->set_replayed_inputs(report->restoration.replayed_inputs);
  response->set_nodes_moved(report->moved.moved);
  response->set_max_correction_m(report->moved.max_moved_m);
  response->set_mean_correction_m(report->moved.mean_moved_m);
  for (const NodeMove& move : report->moved.moves) *response->add_moves() = ToProto(move);
  return grpc::Status::OK;
}

grpc::Status MapServiceImpl::ApproveClosure(grpc::ServerContext* context,
                                            const v1::ApproveClosureRequest* request,
                                            v1::ApproveClosureResponse* response) {
  absl::StatusOr<std::string> actor =
      DecidingOperator(*context, request->map(), request->operator_id(), request->closure_id());
  if (!actor.ok()) return ToGrpc(actor.status());
  absl::StatusOr<std::shared_ptr<MapSession>> session = registry_->Get(request->map());
  if (!session.ok()) return ToGrpc(session.status());
  absl::StatusOr<ApprovalReport> report = (*session)->Approve(
      ClosureId(request->closure_id()), request->dry_run(), *actor, request->reason());
  if (!report.ok()) return ToGrpc(report.status());
  response->set_dry_run(report->dry_run);
  response->set_closure_id(report->approval.closure.value());
  response->set_version(report->approval.version.value());
  response->set_released_robot(report->released_robot);
  response->set_actor(report->approval.actor);
  return grpc::Status::OK;
}

namespace {

absl::StatusOr<std::vector<GraphNode>> NodesAt(MapStore& store, MapId map, VersionId version,
                                               int page_size) {
  LM_ASSIGN_OR_RETURN(
      GraphPage graph,
      ReadWholeGraph(store, map, version, {.page_size = page_size, .with_edges = false}));
  std::vector<GraphNode> nodes;
  nodes.reserve(graph.nodes.size());
  for (const NodeRecord& node : graph.nodes) {
    nodes.push_back({node.id, node.T_world_node, node.variance});
  }
  return nodes;
}

}  // namespace

grpc::Status MapServiceImpl::DiffVersions(grpc::ServerContext* context,
                                          const v1::DiffVersionsRequest* request,
                                          v1::DiffVersionsResponse* response) {
  if (grpc::Status denied = auth_->Check(*context, Action::kRead, request->map()); !denied.ok()) {
    return denied;
  }
  if (request->from_version() <= 0) {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "from_version must be > 0");
  }
  if (request->to_version() < 0) {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "to_version is negative");
  }
  if (!(request->min_move_m() >= 0)) {
    return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, "min_move_m must be >= 0");
  }
  MapStore& store = *registry_->store();
  absl::StatusOr<MapRecord> map = store.GetMap(request->map());
  if (!map.ok()) return ToGrpc(map.status());
  const VersionId to = request->to_version() == 0 ? VersionId() : VersionId(request->to_version());
  absl::StatusOr<std::vector<GraphNode>> from_nodes =
      NodesAt(store, map->id, VersionId(request->from_version()), options_.max_graph_page);
  if (!from_nodes.ok()) return ToGrpc(from_nodes.status());
  absl::StatusOr<std::vector<GraphNode>> to_nodes =
      NodesAt(store, map->id, to, options_.max_graph_page);
  if (!to_nodes.ok()) return ToGrpc(to_nodes.status());
  NodeDiffOptions diff_options = options_.diff;
  if (request->min_move_m() > 0) diff_options.min_move_m = request->min_move_m();
  const NodeDiff diff = DiffNodePoses(*from_nodes, *to_nodes, diff_options);
  response->set_from_version(request->from_version());
  response->set_to_version(request->to_version());
  response->set_nodes_compared(diff.compared);
  response->set_nodes_moved(diff.moved);
  response->set_nodes_added(diff.added);
  response->set_nodes_removed(diff.removed);
  response->set_max_moved_m(diff.max_moved_m);
  response->set_mean_moved_m(diff.mean_moved_m);
  for (const NodeMove& move : diff.moves) *response->add_moves() = ToProto(move);
  return grpc::Status::OK;
}

}  // namespace loopmap
