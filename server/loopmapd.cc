#include "server/loopmapd.h"

#include <signal.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <thread>

#include "CLI/CLI.hpp"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "base/cli_choice.h"
#include "base/clock.h"
#include "base/status_macros.h"
#include "grpcpp/grpcpp.h"
#include "grpcpp/health_check_service_interface.h"
#include "httplib.h"
#include "server/auth/call_authorizer.h"
#include "server/auth/first_admin_token.h"
#include "server/http_api.h"
#include "server/map_registry.h"
#include "server/map_service.h"
#include "server/server_metrics.h"
#include "server/token_service.h"
#include "storage/sqlite/sqlite_token_store.h"

namespace loopmap {
void AddLoopmapdFlags(CLI::App& app, LoopmapdConfig& config) {
  EngineOptions& engine = config.session.engine;
  app.add_option("--db", config.db, "SQLite map database, created and migrated on first start")
      ->required();
  app.add_option("--listen", config.listen, "HOST:PORT to serve on (port 0: any free port)")
      ->capture_default_str();
  app.add_flag_callback(
      "--no-auth", [&config] { config.auth = false; },
      "serve every call without a token (development, loopback addresses only; default: "
      "every call needs a bearer token)");
  app.add_flag("--insecure", config.insecure,
               "allow a non-loopback --listen without TLS, or with --no-auth");
  app.add_option("--tls-cert", config.tls_cert, "PEM certificate chain: serve TLS (with --tls-key)")
      ->check(CLI::ExistingFile);
  app.add_option("--tls-key", config.tls_key, "PEM private key of --tls-cert")
      ->check(CLI::ExistingFile);
  app.add_option("--http", config.http,
                 "HOST:PORT of the HTTP surface: JSON API, /metrics, /healthz (port 0: any free "
                 "port; HTTPS with --tls-cert); unset: none");
  app.add_option("--max-batch", config.session.max_batch,
                 "most keyframes persisted per transaction (group commit)")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  AddChoice(app, "--sync", config.sync,
            {{"full", SqliteOptions::Synchronous::kFull},
             {"normal", SqliteOptions::Synchronous::kNormal}},
            "full: fsync every commit (survives power loss); normal: survives kill -9 only");
  AddChoice(app, "--backend", engine.backend,
            {{"batch", GraphBackend::kBatch},
             {"ceres", GraphBackend::kBatch},  // The older name of batch.
             {"incremental", GraphBackend::kIncremental},
             {"relaxation", GraphBackend::kRelaxation}},
            "graph correction after a closure (batch: the whole graph by least squares)");
  AddChoice(app, "--batch-solver", engine.optimizer.backend,
            {{"gauss-newton", Se2OptimizerOptions::Backend::kGaussNewton},
             {"ceres", Se2OptimizerOptions::Backend::kCeres}},
            "--backend batch: Ceres' Levenberg-Marquardt iterates without Ceres (gauss-newton) "
            "or Ceres itself");
  app.add_option("--uncertain-below-inliers", engine.validation.uncertain_below_inliers,
                 "image closures verified by fewer inliers are pending until validated; 0 = never")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--validating-min-inliers", engine.validation.validating_min_inliers,
                 "inliers a match judging a pending closure needs; unset, the band's edge")
      ->check(CLI::NonNegativeNumber)
      ->default_str("--uncertain-below-inliers");
  app.add_option("--absence-margin-m", engine.validation.absence_margin_m,
                 "a validating match must not favour the closure's absence by more than this; "
                 "negative = off")
      ->capture_default_str();
  AddChoice(app, "--reregister-validated", engine.validation.reregister_validated,
            {{"on", true}, {"off", false}},
            "a validated position-only closure gets its metric pose as a second loop edge "
            "(off: aliased places that pass validation would join with centimetre sigmas)");
  AddChoice(app, "--closure-pose", engine.detection.metric_from_depth,
            {{"metric", true}, {"position", false}},
            "panorama closures with depth: registered relative pose, or position only");
  AddChoice(app, "--scan-odometry", engine.scan_odometry.enabled, {{"on", true}, {"off", false}},
            "consecutive laser scans registered into the odometry edge, or odometry alone");
  app.add_option("--laser-doubtful-correction-m", engine.validation.laser_doubtful_correction_m,
                 "a laser closure moving the robot more than this is pending until the next "
                 "scans agree; 0 = never")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--proposed-uncertain-below-score",
                 engine.validation.proposed_uncertain_below_score,
                 "a robot's proposed loop scored below this is pending until validated or "
                 "approved; 0 = never (for robots that do not follow navigation)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_option("--max-loop-chi2", engine.quarantine.max_loop_chi2,
                 "quarantine a closure whose residual chi2 after the solve exceeds this; 0 = never")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
}

bool IsLoopbackAddress(const std::string& address) {
  if (absl::StartsWith(address, "unix:")) return true;
  const size_t colon = address.rfind(':');
  const std::string host = colon == std::string::npos ? address : address.substr(0, colon);
  return absl::StartsWith(host, "127.") || host == "localhost" || host == "[::1]";
}

namespace {

// Why `address` (given by `flag`), not loopback, may not be served.
absl::Status CheckNetworkAddress(const LoopmapdConfig& config, const char* flag,
                                 const std::string& address) {
  if (!config.auth) {
    return absl::InvalidArgumentError(absl::StrCat(
        "--no-auth on ", flag, " ", address,
        ", which is not a loopback address: anyone on the network could roll back closures "
        "(pass --insecure if that is really meant)"));
  }
  if (config.tls_cert.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat(flag, " ", address,
                     " is not a loopback address: serve TLS (--tls-cert, --tls-key) so tokens "
                     "do not cross the network in the clear, or pass --insecure"));
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status CheckListenPolicy(const LoopmapdConfig& config) {
  if (config.tls_cert.empty() != config.tls_key.empty()) {
    return absl::InvalidArgumentError(config.tls_cert.empty() ? "--tls-key needs --tls-cert"
                                                              : "--tls-cert needs --tls-key");
  }
  for (const auto& [flag, address] :
       {std::pair<const char*, std::string>{"--listen", config.listen}, {"--http", config.http}}) {
    if (address.empty() || IsLoopbackAddress(address) || config.insecure) continue;
    LM_RETURN_IF_ERROR(CheckNetworkAddress(config, flag, address));
  }
  return absl::OkStatus();
}

namespace {

absl::StatusOr<std::string> ReadWholeFile(const std::string& path, const std::string& flag) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat(flag, ": cannot read ", path));
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> ServerCredentials(
    const LoopmapdConfig& config) {
  if (config.tls_cert.empty()) return grpc::InsecureServerCredentials();
  grpc::SslServerCredentialsOptions options;
  grpc::SslServerCredentialsOptions::PemKeyCertPair pair;
  LM_ASSIGN_OR_RETURN(pair.cert_chain, ReadWholeFile(config.tls_cert, "--tls-cert"));
  LM_ASSIGN_OR_RETURN(pair.private_key, ReadWholeFile(config.tls_key, "--tls-key"));
  options.pem_key_cert_pairs.push_back(std::move(pair));
  return grpc::SslServerCredentials(options);
}

}  // namespace

int RunLoopmapd(const LoopmapdConfig& config, FaultInjector* faults) {
  // Block the stop signals in every thread gRPC will start; one thread waits
  // for them synchronously, so shutdown runs in ordinary code, not a handler.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGTERM);
  sigaddset(&stop_signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

  if (absl::Status policy = CheckListenPolicy(config); !policy.ok()) {
    std::fprintf(stderr, "loopmapd: %s\n", std::string(policy.message()).c_str());
    return 1;
  }
  // After the mask: making credentials starts gRPC's threads.
  absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> credentials = ServerCredentials(config);
  if (!credentials.ok()) {
    std::fprintf(stderr, "loopmapd: %s\n", std::string(credentials.status().message()).c_str());
    return 1;
  }

  SystemClock clock;
  SqliteOptions store_options;
  store_options.clock = &clock;
  store_options.synchronous = config.sync;
  store_options.faults = faults;
  absl::StatusOr<std::unique_ptr<SqliteMapStore>> store =
      SqliteMapStore::Open(config.db, store_options);
  if (!store.ok()) {
    std::fprintf(stderr, "loopmapd: cannot open %s: %s\n", config.db.c_str(),
                 store.status().ToString().c_str());
    return 1;
  }

  absl::StatusOr<std::unique_ptr<SqliteTokenStore>> tokens = SqliteTokenStore::Open(config.db);
  if (!tokens.ok()) {
    std::fprintf(stderr, "loopmapd: cannot open the tokens of %s: %s\n", config.db.c_str(),
                 tokens.status().ToString().c_str());
    return 1;
  }
  if (config.auth) {
    const std::string admin_path = AdminTokenPath(config.db);
    absl::StatusOr<bool> minted = EnsureFirstAdminToken(**tokens, clock, admin_path);
    if (!minted.ok()) {
      std::fprintf(stderr, "loopmapd: cannot make the first admin token: %s\n",
                   minted.status().ToString().c_str());
      return 1;
    }
    if (*minted) {
      std::fprintf(stderr, "loopmapd: first admin token written to %s (mode 0600)\n",
                   admin_path.c_str());
    }
  }
  const CallAuthorizer auth(config.auth ? tokens->get() : nullptr, &clock);

  MapSessionOptions session_options = config.session;
  session_options.faults = faults;
  auto registry = std::make_unique<MapRegistry>(store->get(), session_options, &clock);
  ServerMetrics metrics;
  MapServiceImpl service(registry.get(), {}, &auth, &metrics);
  HttpApi http_api(registry.get(), &auth, &metrics, config.db, !config.tls_cert.empty());
  TokenServiceImpl token_service(tokens->get(), &auth, &clock);

  grpc::EnableDefaultHealthCheckService(true);
  grpc::ServerBuilder builder;
  int port = 0;
  builder.AddListeningPort(config.listen, *credentials, &port);
  builder.RegisterService(&service);
  builder.RegisterService(&token_service);
  builder.SetMaxReceiveMessageSize(64 << 20);
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (server == nullptr || port == 0) {
    std::fprintf(stderr, "loopmapd: cannot listen on %s\n", config.listen.c_str());
    return 1;
  }
  const std::string host = config.listen.substr(0, config.listen.rfind(':'));
  std::printf("loopmapd listening on %s:%d db=%s auth=%s tls=%s\n", host.c_str(), port,
              config.db.c_str(), config.auth ? "on" : "off",
              config.tls_cert.empty() ? "off" : "on");
  std::fflush(stdout);

  // The HTTP surface, on its own threads (cpp-httplib's pool).
  std::unique_ptr<httplib::Server> http;
  std::thread http_thread;
  if (!config.http.empty()) {
    http = config.tls_cert.empty() ? std::make_unique<httplib::Server>()
                                   : std::make_unique<httplib::SSLServer>(config.tls_cert.c_str(),
                                                                          config.tls_key.c_str());
    if (!http->is_valid()) {
      std::fprintf(stderr, "loopmapd: --http: cannot use --tls-cert/--tls-key\n");
      server->Shutdown();
      return 1;
    }
    http_api.Register(*http);
    const size_t colon = config.http.rfind(':');
    int http_port = 0;
    if (colon == std::string::npos ||
        !absl::SimpleAtoi(config.http.substr(colon + 1), &http_port)) {
      std::fprintf(stderr, "loopmapd: --http %s is not HOST:PORT\n", config.http.c_str());
      server->Shutdown();
      return 1;
    }
    std::string http_host = config.http.substr(0, colon);
    if (http_host.size() > 2 && http_host.front() == '[') {
      http_host = http_host.substr(1, http_host.size() - 2);
    }
    if (http_port == 0) {
      http_port = http->bind_to_any_port(http_host);
    } else if (!http->bind_to_port(http_host, http_port)) {
      http_port = -1;
    }
    if (http_port <= 0) {
      std::fprintf(stderr, "loopmapd: cannot listen on --http %s\n", config.http.c_str());
      server->Shutdown();
      return 1;
    }
    std::printf("loopmapd http on %s:%d tls=%s\n", config.http.substr(0, colon).c_str(), http_port,
                config.tls_cert.empty() ? "off" : "on");
    std::fflush(stdout);
    http_thread = std::thread([&] { http->listen_after_bind(); });
  }

  std::thread stopper([&] {
    int signal = 0;
    sigwait(&stop_signals, &signal);
    std::fprintf(stderr, "loopmapd: signal %d, shutting down\n", signal);
    server->GetHealthCheckService()->Shutdown();
    // Calls in flight get a few seconds to finish; their sessions then drain.
    server->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(5));
  });
  server->Wait();
  stopper.join();
  if (http != nullptr) {
    http->stop();
    http_thread.join();
  }
  registry->CloseAll();  // Every queued keyframe is committed or refused.
  registry.reset();
  tokens->reset();
  store->reset();  // Closes the database.
  std::fprintf(stderr, "loopmapd: stopped cleanly\n");
  return 0;
}

}  // namespace loopmap
