// InProcessServer: loopmapd assembled in ingest_bench's process exactly as
// server/loopmapd_main.cc assembles it (SqliteMapStore, MapRegistry,
// MapServiceImpl, grpc::ServerBuilder with the health service), listening on
// a free port of 127.0.0.1, so the bench measures what loopmapd would do.
//
// Thread-safety: Start() and Stop() from one thread; the server runs on
// gRPC's threads and one writer thread per open map.
#ifndef LOOPMAP_BENCH_INGEST_SERVER_H_
#define LOOPMAP_BENCH_INGEST_SERVER_H_

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "base/clock.h"
#include "grpcpp/grpcpp.h"
#include "server/auth/call_authorizer.h"
#include "server/map_registry.h"
#include "server/map_service.h"
#include "storage/sqlite/sqlite_map_store.h"
#include "storage/sqlite/sqlite_token_store.h"

namespace loopmap::bench {

struct ServerConfig {
  std::string db_path;
  int max_batch = 256;  // MapSessionOptions::max_batch, loopmapd's --max-batch.
  SqliteOptions::Synchronous synchronous = SqliteOptions::Synchronous::kFull;
  // As loopmapd without --no-auth: every call checked against the tokens of
  // the database (its first admin token is token()).
  bool auth = false;
};

class InProcessServer {
 public:
  static absl::StatusOr<std::unique_ptr<InProcessServer>> Start(const ServerConfig& config);
  ~InProcessServer() { Stop(); }

  int port() const { return port_; }
  // The admin token's secret with auth on; empty otherwise.
  const std::string& token() const { return token_; }
  // As loopmapd on SIGTERM: stop calls, drain the sessions, close the database.
  void Stop();

 private:
  InProcessServer() = default;

  SystemClock clock_;
  std::unique_ptr<SqliteMapStore> store_;
  std::unique_ptr<MapRegistry> registry_;
  std::unique_ptr<SqliteTokenStore> tokens_;
  std::unique_ptr<CallAuthorizer> auth_;
  std::unique_ptr<MapServiceImpl> service_;
  std::unique_ptr<grpc::Server> server_;
  int port_ = 0;
  std::string token_;
};

}  // namespace loopmap::bench

#endif  // LOOPMAP_BENCH_INGEST_SERVER_H_
