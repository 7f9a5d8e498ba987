#include "bench/ingest_server.h"

#include <chrono>
#include <fstream>

#include "absl/strings/str_format.h"
#include "grpcpp/health_check_service_interface.h"
#include "server/auth/first_admin_token.h"

namespace loopmap::bench {

absl::StatusOr<std::unique_ptr<InProcessServer>> InProcessServer::Start(
    const ServerConfig& config) {
  std::unique_ptr<InProcessServer> server(new InProcessServer());
  SqliteOptions store_options;
  store_options.clock = &server->clock_;
  store_options.synchronous = config.synchronous;
  absl::StatusOr<std::unique_ptr<SqliteMapStore>> store =
      SqliteMapStore::Open(config.db_path, store_options);
  if (!store.ok()) return store.status();
  server->store_ = *std::move(store);

  MapSessionOptions session_options;
  session_options.max_batch = config.max_batch;
  server->registry_ =
      std::make_unique<MapRegistry>(server->store_.get(), session_options, &server->clock_);
  if (config.auth) {
    absl::StatusOr<std::unique_ptr<SqliteTokenStore>> tokens =
        SqliteTokenStore::Open(config.db_path);
    if (!tokens.ok()) return tokens.status();
    server->tokens_ = *std::move(tokens);
    const std::string path = AdminTokenPath(config.db_path);
    absl::StatusOr<bool> minted = EnsureFirstAdminToken(*server->tokens_, server->clock_, path);
    if (!minted.ok()) return minted.status();
    std::ifstream in(path);
    std::getline(in, server->token_);
  }
  server->auth_ = std::make_unique<CallAuthorizer>(server->tokens_.get(), &server->clock_);
  server->service_ = std::make_unique<MapServiceImpl>(server->registry_.get(), MapServiceOptions{},
                                                      server->auth_.get());

  grpc::EnableDefaultHealthCheckService(true);
  grpc::ServerBuilder builder;
  builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &server->port_);
  builder.RegisterService(server->service_.get());
  builder.SetMaxReceiveMessageSize(64 << 20);
  server->server_ = builder.BuildAndStart();
  if (server->server_ == nullptr || server->port_ == 0) {
    return absl::UnavailableError("cannot listen on 127.0.0.1:0");
  }
  return server;
}

void InProcessServer::Stop() {
  if (server_ == nullptr) return;
  server_->GetHealthCheckService()->Shutdown();
  server_->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(5));
  server_->Wait();
  server_.reset();
  registry_->CloseAll();
  registry_.reset();
  service_.reset();
  auth_.reset();
  tokens_.reset();
  store_.reset();
}

}  // namespace loopmap::bench
