// MapClient: the C++ client of loopmapd (MapService and TokenService), for
// robots, tools and operators.
//
// Every call carries `authorization: Bearer TOKEN` when the client was given a
// token (ClientOptions); over TLS when it was given a CA.
// Unary calls return StatusOr; StreamKeyframes() pipelines keyframes (the
// server acks in order) and reports every ack to a callback, so a caller can
// show progress and knows the last acked sequence number even when the
// server dies mid-stream.
// Thread-safety: a MapClient may be used from several threads.
#ifndef LOOPMAP_CLIENT_MAP_CLIENT_H_
#define LOOPMAP_CLIENT_MAP_CLIENT_H_

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "grpcpp/grpcpp.h"
#include "loopmap/v1/map_service.grpc.pb.h"

namespace loopmap {

struct StreamSummary {
  int64_t sent = 0;
  int64_t acked = 0;
  int64_t last_acked_seq = -1;  // -1 if nothing was acked.
  absl::Status status;          // How the stream ended.
};

struct FullGraph {
  int64_t version = 0;
  std::vector<v1::GraphNode> nodes;
  std::vector<v1::GraphEdge> edges;
};

struct ClientOptions {
  std::string token;   // Empty: no authorization metadata (a --no-auth server).
  std::string tls_ca;  // PEM of the CA to trust; empty: plaintext.
};

class MapClient {
 public:
  explicit MapClient(std::shared_ptr<grpc::Channel> channel, std::string token = "");
  // Connects to "host:port".
  static std::unique_ptr<MapClient> Connect(const std::string& address,
                                            const ClientOptions& options = {});

  absl::StatusOr<v1::DeleteMapResponse> DeleteMap(const std::string& name);
  absl::StatusOr<v1::MapInfo> CreateMap(const std::string& name,
                                        const v1::MapOptions& options = {});
  absl::StatusOr<std::vector<v1::MapInfo>> ListMaps();
  absl::StatusOr<FullGraph> GetGraph(const std::string& map, int64_t version = 0,
                                     int page_size = 0);
  absl::StatusOr<std::vector<v1::VersionInfo>> ListVersions(const std::string& map);
  absl::StatusOr<std::vector<v1::Closure>> ListClosures(const std::string& map);
  absl::StatusOr<v1::GetClosureResponse> GetClosure(const std::string& map, int64_t id);
  absl::StatusOr<v1::RollbackResponse> Rollback(const v1::RollbackRequest& request);
  absl::StatusOr<v1::ApproveClosureResponse> ApproveClosure(
      const v1::ApproveClosureRequest& request);
  absl::StatusOr<v1::DiffVersionsResponse> DiffVersions(const v1::DiffVersionsRequest& request);
  absl::StatusOr<v1::NavigationTarget> GetNavigationTarget(const std::string& map,
                                                           const std::string& robot_id);

  // Streams keyframes produced by `next` (which returns false at the end) and
  // calls `on_ack` for each ack, in order, from the calling thread. At most
  // `max_in_flight` keyframes are unacked at a time: enough to keep the
  // server's group commit full, few enough that an ack is not stuck behind
  // thousands of queued keyframes: the cap bounds ack latency under load at
  // no cost in throughput (bench/ingest_bench's run at client window 512
  // reports ack_latency_ms beside keyframes/s).
  StreamSummary StreamKeyframes(const std::function<bool(v1::Keyframe*)>& next,
                                const std::function<void(const v1::KeyframeResult&)>& on_ack,
                                int max_in_flight = 512);

  // Token management (an unscoped admin token).
  absl::StatusOr<v1::CreateTokenResponse> CreateToken(const v1::CreateTokenRequest& request);
  absl::StatusOr<std::vector<v1::TokenInfo>> ListTokens();
  absl::StatusOr<v1::TokenInfo> RevokeToken(const std::string& name);

 private:
  // A context carrying the token, if any.
  std::unique_ptr<grpc::ClientContext> NewContext() const;

  std::unique_ptr<v1::MapService::Stub> stub_;
  std::unique_ptr<v1::TokenService::Stub> tokens_;
  std::string authorization_;  // "Bearer TOKEN", or empty.
};

absl::Status FromGrpc(const grpc::Status& status);

}  // namespace loopmap

#endif  // LOOPMAP_CLIENT_MAP_CLIENT_H_
