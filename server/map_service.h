// MapServiceImpl: the gRPC face of loopmapd. It only translates messages and
// statuses; ordering, persistence and the engine live in MapSession.
//
// Every method first asks the CallAuthorizer whether the caller may (see
// server/auth/access_policy.h for the roles).
// Thread-safety: gRPC calls every method from its own threads; all state is in
// the (thread-safe) registry.
#ifndef LOOPMAP_SERVER_MAP_SERVICE_H_
#define LOOPMAP_SERVER_MAP_SERVICE_H_

#include "core/graph/node_diff.h"
#include "loopmap/v1/map_service.grpc.pb.h"
#include "server/auth/call_authorizer.h"
#include "server/map_registry.h"
#include "server/server_metrics.h"

namespace loopmap {

struct MapServiceOptions {
  // Keyframes of one stream accepted but not yet acked. Bounds memory per
  // stream while keeping the writer's batches full.
  int max_in_flight_per_stream = 1024;
  // GetGraph's nodes and edges per chunk when the request names no page
  // size, and the most it may name; also the page of the store reads behind
  // a diff.
  int default_graph_page = 1000;
  int max_graph_page = 10000;
  // DiffVersions: what moved means (a request's min_move_m > 0 overrides)
  // and how many of the largest moves the response lists.
  NodeDiffOptions diff;
};

class MapServiceImpl final : public v1::MapService::Service {
 public:
  // `auth` must outlive the service; by default auth is off.
  // `metrics` (may be null) counts acks; it must outlive the service too.
  MapServiceImpl(MapRegistry* registry, MapServiceOptions options,
                 const CallAuthorizer* auth = NoAuth(), ServerMetrics* metrics = nullptr)
      : registry_(registry), options_(options), auth_(auth), metrics_(metrics) {}

  // A CallAuthorizer that lets every call through.
  static const CallAuthorizer* NoAuth();

  grpc::Status CreateMap(grpc::ServerContext*, const v1::CreateMapRequest*,
                         v1::CreateMapResponse*) override;
  grpc::Status ListMaps(grpc::ServerContext*, const v1::ListMapsRequest*,
                        v1::ListMapsResponse*) override;
  grpc::Status StreamKeyframes(
      grpc::ServerContext*,
      grpc::ServerReaderWriter<v1::KeyframeResult, v1::Keyframe>* stream) override;
  grpc::Status GetGraph(grpc::ServerContext*, const v1::GetGraphRequest*,
                        grpc::ServerWriter<v1::GraphChunk>* writer) override;
  grpc::Status ListVersions(grpc::ServerContext*, const v1::ListVersionsRequest*,
                            v1::ListVersionsResponse*) override;
  grpc::Status ListClosures(grpc::ServerContext*, const v1::ListClosuresRequest*,
                            v1::ListClosuresResponse*) override;
  grpc::Status GetClosure(grpc::ServerContext*, const v1::GetClosureRequest*,
                          v1::GetClosureResponse*) override;
  grpc::Status GetNavigationTarget(grpc::ServerContext*, const v1::GetNavigationTargetRequest*,
                                   v1::GetNavigationTargetResponse*) override;
  grpc::Status DeleteMap(grpc::ServerContext*, const v1::DeleteMapRequest*,
                         v1::DeleteMapResponse*) override;
  grpc::Status Rollback(grpc::ServerContext*, const v1::RollbackRequest*,
                        v1::RollbackResponse*) override;
  grpc::Status ApproveClosure(grpc::ServerContext*, const v1::ApproveClosureRequest*,
                              v1::ApproveClosureResponse*) override;
  grpc::Status DiffVersions(grpc::ServerContext*, const v1::DiffVersionsRequest*,
                            v1::DiffVersionsResponse*) override;

 private:
  // The actor of a decision on a closure (rollback, approval): the caller
  // must be allowed to decide on `map`; with auth on it is the token's name
  // (an operator_id naming someone else is INVALID_ARGUMENT).
  absl::StatusOr<std::string> DecidingOperator(grpc::ServerContext& context, const std::string& map,
                                               const std::string& operator_id, int64_t closure_id);

  MapRegistry* const registry_;
  const MapServiceOptions options_;
  const CallAuthorizer* const auth_;
  ServerMetrics* const metrics_;
};

// Before a map is deleted: revokes every token scoped to it (none when auth
// is off), so that a map made later under the same name does not honour
// them, even if the deletion then fails. Their names; NOT_FOUND for an
// unknown map (nothing revoked).
absl::StatusOr<std::vector<std::string>> RevokeTokensOfMap(MapStore& store,
                                                           const CallAuthorizer& auth,
                                                           const std::string& map);

// absl::Status -> grpc::Status with the same code and message.
grpc::Status ToGrpc(const absl::Status& status);

}  // namespace loopmap

#endif  // LOOPMAP_SERVER_MAP_SERVICE_H_
