#include "client/map_client.h"

#include <condition_variable>
#include <mutex>
#include <thread>

namespace loopmap {

absl::Status FromGrpc(const grpc::Status& status) {
  if (status.ok()) return absl::OkStatus();
  return absl::Status(static_cast<absl::StatusCode>(status.error_code()), status.error_message());
}

MapClient::MapClient(std::shared_ptr<grpc::Channel> channel, std::string token)
    : stub_(v1::MapService::NewStub(channel)),
      tokens_(v1::TokenService::NewStub(channel)),
      authorization_(token.empty() ? "" : "Bearer " + token) {}

std::unique_ptr<MapClient> MapClient::Connect(const std::string& address,
                                              const ClientOptions& options) {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(64 << 20);
  args.SetMaxSendMessageSize(64 << 20);
  std::shared_ptr<grpc::ChannelCredentials> credentials = grpc::InsecureChannelCredentials();
  if (!options.tls_ca.empty()) {
    grpc::SslCredentialsOptions tls;
    tls.pem_root_certs = options.tls_ca;
    credentials = grpc::SslCredentials(tls);
  }
  return std::make_unique<MapClient>(grpc::CreateCustomChannel(address, credentials, args),
                                     options.token);
}

std::unique_ptr<grpc::ClientContext> MapClient::NewContext() const {
  auto context = std::make_unique<grpc::ClientContext>();
  if (!authorization_.empty()) context->AddMetadata("authorization", authorization_);
  return context;
}

namespace {

// One unary call: a fresh context, the stub method, the status translated.
template <typename Request, typename Response, typename Stub, typename Method>
absl::StatusOr<Response> Call(Stub& stub, Method method, const Request& request,
                              std::unique_ptr<grpc::ClientContext> context) {
  Response response;
  const grpc::Status status = (stub.*method)(context.get(), request, &response);
  if (!status.ok()) return FromGrpc(status);
  return response;
}

}  // namespace

absl::StatusOr<v1::DeleteMapResponse> MapClient::DeleteMap(const std::string& name) {
  v1::DeleteMapRequest request;
  request.set_name(name);
  return Call<v1::DeleteMapRequest, v1::DeleteMapResponse>(*stub_, &v1::MapService::Stub::DeleteMap,
                                                           request, NewContext());
}

absl::StatusOr<v1::MapInfo> MapClient::CreateMap(const std::string& name,
                                                 const v1::MapOptions& options) {
  v1::CreateMapRequest request;
  *request.mutable_options() = options;
  request.set_name(name);
  absl::StatusOr<v1::CreateMapResponse> response =
      Call<v1::CreateMapRequest, v1::CreateMapResponse>(*stub_, &v1::MapService::Stub::CreateMap,
                                                        request, NewContext());
  if (!response.ok()) return response.status();
  return response->map();
}

absl::StatusOr<std::vector<v1::MapInfo>> MapClient::ListMaps() {
  absl::StatusOr<v1::ListMapsResponse> response = Call<v1::ListMapsRequest, v1::ListMapsResponse>(
      *stub_, &v1::MapService::Stub::ListMaps, {}, NewContext());
  if (!response.ok()) return response.status();
  return std::vector<v1::MapInfo>(response->maps().begin(), response->maps().end());
}

absl::StatusOr<FullGraph> MapClient::GetGraph(const std::string& map, int64_t version,
                                              int page_size) {
  std::unique_ptr<grpc::ClientContext> context = NewContext();
  v1::GetGraphRequest request;
  request.set_map(map);
  request.set_version(version);
  request.set_page_size(page_size);
  std::unique_ptr<grpc::ClientReader<v1::GraphChunk>> reader =
      stub_->GetGraph(context.get(), request);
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
          *stub_, &v1::MapService::Stub::ListVersions, request, NewContext());
  if (!response.ok()) return response.status();
  return std::vector<v1::VersionInfo>(response->versions().begin(), response->versions().end());
}

absl::StatusOr<std::vector<v1::Closure>> MapClient::ListClosures(const std::string& map) {
  v1::ListClosuresRequest request;
  request.set_map(map);
  absl::StatusOr<v1::ListClosuresResponse> response =
      Call<v1::ListClosuresRequest, v1::ListClosuresResponse>(
          *stub_, &v1::MapService::Stub::ListClosures, request, NewContext());
  if (!response.ok()) return response.status();
  return std::vector<v1::Closure>(response->closures().begin(), response->closures().end());
}

absl::StatusOr<v1::GetClosureResponse> MapClient::GetClosure(const std::string& map, int64_t id) {
  v1::GetClosureRequest request;
  request.set_map(map);
  request.set_closure_id(id);
  return Call<v1::GetClosureRequest, v1::GetClosureResponse>(
      *stub_, &v1::MapService::Stub::GetClosure, request, NewContext());
}

absl::StatusOr<v1::RollbackResponse> MapClient::Rollback(const v1::RollbackRequest& request) {
  return Call<v1::RollbackRequest, v1::RollbackResponse>(*stub_, &v1::MapService::Stub::Rollback,
                                                         request, NewContext());
}

absl::StatusOr<v1::ApproveClosureResponse> MapClient::ApproveClosure(
    const v1::ApproveClosureRequest& request) {
  return Call<v1::ApproveClosureRequest, v1::ApproveClosureResponse>(
      *stub_, &v1::MapService::Stub::ApproveClosure, request, NewContext());
}

absl::StatusOr<v1::DiffVersionsResponse> MapClient::DiffVersions(
    const v1::DiffVersionsRequest& request) {
  return Call<v1::DiffVersionsRequest, v1::DiffVersionsResponse>(
      *stub_, &v1::MapService::Stub::DiffVersions, request, NewContext());
}

absl::StatusOr<v1::NavigationTarget> MapClient::GetNavigationTarget(const std::string& map,
                                                                    const std::string& robot_id) {
  v1::GetNavigationTargetRequest request;
  request.set_map(map);
  request.set_robot_id(robot_id);
  absl::StatusOr<v1::GetNavigationTargetResponse> response =
      Call<v1::GetNavigationTargetRequest, v1::GetNavigationTargetResponse>(
          *stub_, &v1::MapService::Stub::GetNavigationTarget, request, NewContext());
  if (!response.ok()) return response.status();
  return response->navigation();
}

absl::StatusOr<v1::CreateTokenResponse> MapClient::CreateToken(
    const v1::CreateTokenRequest& request) {
  return Call<v1::CreateTokenRequest, v1::CreateTokenResponse>(
      *tokens_, &v1::TokenService::Stub::CreateToken, request, NewContext());
}

absl::StatusOr<std::vector<v1::TokenInfo>> MapClient::ListTokens() {
  absl::StatusOr<v1::ListTokensResponse> response =
      Call<v1::ListTokensRequest, v1::ListTokensResponse>(
          *tokens_, &v1::TokenService::Stub::ListTokens, {}, NewContext());
  if (!response.ok()) return response.status();
  return std::vector<v1::TokenInfo>(response->tokens().begin(), response->tokens().end());
}

absl::StatusOr<v1::TokenInfo> MapClient::RevokeToken(const std::string& name) {
  v1::RevokeTokenRequest request;
  request.set_name(name);
  absl::StatusOr<v1::RevokeTokenResponse> response =
      Call<v1::RevokeTokenRequest, v1::RevokeTokenResponse>(
          *tokens_, &v1::TokenService::Stub::RevokeToken, request, NewContext());
  if (!response.ok()) return response.status();
  return response->token();
}

StreamSummary MapClient::StreamKeyframes(
    const std::function<bool(v1::Keyframe*)>& next,
    const std::function<void(const v1::KeyframeResult&)>& on_ack, int max_in_flight) {
  StreamSummary summary;
  std::unique_ptr<grpc::ClientContext> context = NewContext();
  std::shared_ptr<grpc::ClientReaderWriter<v1::Keyframe, v1::KeyframeResult>> stream =
      stub_->StreamKeyframes(context.get());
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
