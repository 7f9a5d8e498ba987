#include "server/loopmapd.h"

#include <signal.h>

#include <chrono>
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <thread>

#include "CLI/CLI.hpp"
#include "base/cli_choice.h"
#include "base/clock.h"
#include "grpcpp/grpcpp.h"
#include "grpcpp/health_check_service_interface.h"
#include "server/map_registry.h"
#include "server/map_service.h"

namespace loopmap {
void AddLoopmapdFlags(CLI::App& app, LoopmapdConfig& config) {
  EngineOptions& engine = config.session.engine;
  app.add_option("--db", config.db, "SQLite map database, created and migrated on first start")
      ->required();
  app.add_option("--listen", config.listen, "HOST:PORT to serve on (port 0: any free port)")
      ->capture_default_str();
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
  app.add_option("--max-loop-chi2", engine.quarantine.max_loop_chi2,
                 "quarantine a closure whose residual chi2 after the solve exceeds this; 0 = never")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
}

int RunLoopmapd(const LoopmapdConfig& config, FaultInjector* faults) {
  // Block the stop signals in every thread gRPC will start; one thread waits
  // for them synchronously, so shutdown runs in ordinary code, not a handler.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGTERM);
  sigaddset(&stop_signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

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

  MapSessionOptions session_options = config.session;
  session_options.faults = faults;
  auto registry = std::make_unique<MapRegistry>(store->get(), session_options, &clock);
  MapServiceImpl service(registry.get(), {});

  grpc::EnableDefaultHealthCheckService(true);
  grpc::ServerBuilder builder;
  int port = 0;
  builder.AddListeningPort(config.listen, grpc::InsecureServerCredentials(), &port);
  builder.RegisterService(&service);
  builder.SetMaxReceiveMessageSize(64 << 20);
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (server == nullptr || port == 0) {
    std::fprintf(stderr, "loopmapd: cannot listen on %s\n", config.listen.c_str());
    return 1;
  }
  const std::string host = config.listen.substr(0, config.listen.rfind(':'));
  std::printf("loopmapd listening on %s:%d db=%s\n", host.c_str(), port, config.db.c_str());
  std::fflush(stdout);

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
  registry->CloseAll();  // Every queued keyframe is committed or refused.
  registry.reset();
  store->reset();  // Closes the database.
  std::fprintf(stderr, "loopmapd: stopped cleanly\n");
  return 0;
}

}  // namespace loopmap
