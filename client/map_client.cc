#include "client/map_client.h"

#include <condition_variable>
#include <mutex>
#include <thread>

namespace loopmap {

absl::Status FromGrpc(const grpc::Status& status) {
  if (status.ok()) return absl::OkStatus();
  return absl::Status(static_cast<absl::StatusCode>(status.error_code()), status.error_message());
}

MapClient::MapClient(std::shared_ptr<grpc::Channel> channel)
    : stub_(v1::MapService::NewStub(std::move(channel))) {}

std::unique_ptr<MapClient> MapClient::Connect(const std::string& address) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(64 << 20);
  args.SetMaxSendMessageSize(64 << 20);
  return std::make_unique<MapClient>(
      grpc::CreateCustomChannel(address, grpc::InsecureChannelCredentials(), args));
}

namespace {

// One unary call: a fresh context, the stub method, the status translated.
template <typename Request, typename Response, typename Method>
absl::StatusOr<Response> Call(v1::MapService::Stub& stub, Method method, const Request& request) {
  grpc::ClientContext context;
  Response response;
  const grpc::Status status = (stub.*method)(&context, request, &response);
  if (!status.ok()) return FromGrpc(status);
  return response;
}

}  // namespace

absl::StatusOr<v1::MapInfo> MapClient::CreateMap(const std::string& name,
                                                 const v1::MapOptions& options) {
  v1::CreateMapRequest request;
  *request.mutable_options() = options;
  request.set_name(name);
  absl::StatusOr<v1::CreateMapResponse> response =
      Call<v1::CreateMapRequest, v1::CreateMapResponse>(*stub_, &v1::MapService::Stub::CreateMap,
                                                        request);
  if (!response.ok()) return response.status();
  return response->map();
}

absl::StatusOr<std::vector<v1::MapInfo>> MapClient::ListMaps() {
  absl::StatusOr<v1::ListMapsResponse> response =
      Call<v1::ListMapsRequest, v1::ListMapsResponse>(*stub_, &v1::MapService::Stub::ListMaps, {});
  if (!response.ok()) return response.status();
  return std::vector<v1::MapInfo>(response->maps().begin(), response->maps().end());
}

absl::StatusOr<FullGraph> MapClient::GetGraph(const std::string& map, int64_t version,
                                              int page_size) {
  grpc::ClientContext context;
  v1::GetGraphRequest request;
  request.set_map(map);
  request.set_version(version);
  request.set_page_size(page_size);
  std::unique_ptr<grpc::ClientReader<v1::GraphChunk>> reader = stub_->GetGraph(&context, request);
  FullGraph graph;
  v1::GraphChunk chunk;
  while (reader->Read(&chunk)) {
    graph.version = chunk.version();
    for (auto& node : *chunk.mutable_nodes()) graph.nodes.push_back(std::move(node));
    for (auto& edge : *chunk.mutable_edges()) graph.edges.push_back(std::move(edge));
  }
  grpc::Status status = reader->Finish();
  if (!status.ok()) return FromGrpc(status);
  return graph;
}

absl::StatusOr<std::vector<v1::VersionInfo>> MapClient::ListVersions(const std::string& map) {
  v1::ListVersionsRequest request;
  request.set_map(map);
  absl::StatusOr<v1::ListVersionsResponse> response =
      Call<v1::ListVersionsRequest, v1::ListVersionsResponse>(
          *stub_, &v1::MapService::Stub::ListVersions, request);
  if (!response.ok()) return response.status();
  return std::vector<v1::VersionInfo>(response->versions().begin(), response->versions().end());
}

absl::StatusOr<std::vector<v1::Closure>> MapClient::ListClosures(const std::string& map) {
  v1::ListClosuresRequest request;
  request.set_map(map);
  absl::StatusOr<v1::ListClosuresResponse> response =
      Call<v1::ListClosuresRequest, v1::ListClosuresResponse>(
          *stub_, &v1::MapService::Stub::ListClosures, request);
  if (!response.ok()) return response.status();
  return std::vector<v1::Closure>(response->closures().begin(), response->closures().end());
}

absl::StatusOr<v1::GetClosureResponse> MapClient::GetClosure(const std::string& map, int64_t id) {
  v1::GetClosureRequest request;
  request.set_map(map);
  request.set_closure_id(id);
  return Call<v1::GetClosureRequest, v1::GetClosureResponse>(
      *stub_, &v1::MapService::Stub::GetClosure, request);
}

absl::StatusOr<v1::RollbackResponse> MapClient::Rollback(const v1::RollbackRequest& request) {
  return Call<v1::RollbackRequest, v1::RollbackResponse>(*stub_, &v1::MapService::Stub::Rollback,
                                                         request);
}

absl::StatusOr<v1::DiffVersionsResponse> MapClient::DiffVersions(
    const v1::DiffVersionsRequest& request) {
  return Call<v1::DiffVersionsRequest, v1::DiffVersionsResponse>(
      *stub_, &v1::MapService::Stub::DiffVersions, request);
}

absl::StatusOr<v1::NavigationTarget> MapClient::GetNavigationTarget(const std::string& map,
                                                                    const std::string& robot_id) {
  v1::GetNavigationTargetRequest request;
  request.set_map(map);
  request.set_robot_id(robot_id);
  absl::StatusOr<v1::GetNavigationTargetResponse> response =
      Call<v1::GetNavigationTargetRequest, v1::GetNavigationTargetResponse>(
          *stub_, &v1::MapService::Stub::GetNavigationTarget, request);
  if (!response.ok()) return response.status();
  return response->navigation();
}

StreamSummary MapClient::StreamKeyframes(
    const std::function<bool(v1::Keyframe*)>& next,
    const std::function<void(const v1::KeyframeResult&)>& on_ack, int max_in_flight) {
  StreamSummary summary;
  grpc::ClientContext context;
  std::shared_ptr<grpc::ClientReaderWriter<v1::Keyframe, v1::KeyframeResult>> stream =
      stub_->StreamKeyframes(&context);
  std::mutex mu;
  std::condition_variable cv;
  int64_t in_flight = 0;
  bool reading_done = false;
  // Keyframes go out on their own thread so acks are read while sending.
  std::thread sender([&] {
    v1::Keyframe keyframe;
    while (next(&keyframe)) {
      {
        std::unique_lock<std::mutex> lock(mu);
        cv.wait(lock, [&] { return reading_done || in_flight < max_in_flight; });
        if (reading_done) break;  // The stream ended; Finish() says why.
        ++in_flight;
      }
      if (!stream->Write(keyframe)) break;
      ++summary.sent;
      keyframe.Clear();
    }
    stream->WritesDone();
  });
  v1::KeyframeResult result;
  while (stream->Read(&result)) {
    {
      std::lock_guard<std::mutex> lock(mu);
      --in_flight;
    }
    cv.notify_one();
    ++summary.acked;
    summary.last_acked_seq = result.acked_seq();
    on_ack(result);
  }
  {
    std::lock_guard<std::mutex> lock(mu);
    reading_done = true;
  }
  cv.notify_one();
  sender.join();
  summary.status = FromGrpc(stream->Finish());
  return summary;
}

}  // namespace loopmap
