// loopmapd: the loopmap map server.
//
//   loopmapd --db PATH --listen HOST:PORT [--max-batch N] [--sync full|normal]
//            [--backend ceres|incremental|relaxation] [--uncertain-below-inliers N]
//            [--validating-min-inliers N] [--max-loop-chi2 X]
//
// Opens (creating and migrating) the SQLite map database, serves MapService and
// the standard gRPC health service, and on SIGTERM/SIGINT stops accepting
// calls, lets in-flight commits finish, and closes the database.
#include <signal.h>

#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <string>
#include <thread>

#include "absl/strings/numbers.h"
#include "absl/strings/str_format.h"
#include "base/clock.h"
#include "grpcpp/grpcpp.h"
#include "grpcpp/health_check_service_interface.h"
#include "server/map_registry.h"
#include "server/map_service.h"
#include "storage/sqlite/sqlite_map_store.h"

namespace {

struct Flags {
  std::string db;
  std::string listen = "127.0.0.1:50051";
  int max_batch = 256;
  std::string sync = "full";
  std::string backend = "ceres";
  int uncertain_below_inliers = loopmap::ValidationOptions{}.uncertain_below_inliers;
  int validating_min_inliers = loopmap::ValidationOptions{}.validating_min_inliers;
  double max_loop_chi2 = loopmap::QuarantineOptions{}.max_loop_chi2;
  double absence_margin_m = loopmap::ValidationOptions{}.absence_margin_m;
  std::string closure_pose = "metric";
  std::string scan_odometry = "on";
  double laser_doubtful_correction_m = loopmap::ValidationOptions{}.laser_doubtful_correction_m;
};

[[noreturn]] void Usage(const std::string& error) {
  std::fprintf(stderr,
               "loopmapd: %s\nusage: loopmapd --db PATH --listen HOST:PORT [--max-batch N] "
               "[--sync full|normal] [--backend ceres|incremental|relaxation]\n"
               "                [--uncertain-below-inliers N]  (image closures below N inliers "
               "are validated; 0 = never)\n"
               "                [--validating-min-inliers N]  (a match judging a pending "
               "closure needs N inliers; default: the band's edge)\n"
               "                [--absence-margin-m X]  (a validating match must not favour "
               "the closure's absence by more than X m; negative = off)\n"
               "                [--closure-pose metric|position]  (panorama closures with "
               "depth: registered relative pose, or position-only)\n"
               "                [--scan-odometry on|off]  (consecutive laser scans registered "
               "into the odometry edge, or odometry alone)\n"
               "                [--laser-doubtful-correction-m X]  (a laser closure moving the "
               "robot more than X m is pending until the next scans agree; 0 = never)\n"
               "                [--max-loop-chi2 X]  (quarantine a closure whose residual chi2 "
               "after the solve exceeds X; 0 = never)\n",
               error.c_str());
  std::exit(2);
}

Flags ParseFlags(int argc, char** argv) {
  Flags flags;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) Usage(arg + " needs a value");
      return argv[++i];
    };
    if (arg == "--db") {
      flags.db = value();
    } else if (arg == "--listen") {
      flags.listen = value();
    } else if (arg == "--max-batch") {
      if (!absl::SimpleAtoi(value(), &flags.max_batch) || flags.max_batch < 1) {
        Usage("--max-batch must be a positive integer");
      }
    } else if (arg == "--sync") {
      flags.sync = value();
      if (flags.sync != "full" && flags.sync != "normal") Usage("--sync must be full or normal");
    } else if (arg == "--backend") {
      flags.backend = value();
      if (flags.backend != "ceres" && flags.backend != "incremental" &&
          flags.backend != "relaxation") {
        Usage("--backend must be ceres, incremental or relaxation");
      }
    } else if (arg == "--uncertain-below-inliers") {
      if (!absl::SimpleAtoi(value(), &flags.uncertain_below_inliers) ||
          flags.uncertain_below_inliers < 0) {
        Usage("--uncertain-below-inliers must be a non-negative integer");
      }
    } else if (arg == "--validating-min-inliers") {
      if (!absl::SimpleAtoi(value(), &flags.validating_min_inliers) ||
          flags.validating_min_inliers < 0) {
        Usage("--validating-min-inliers must be a non-negative integer");
      }
    } else if (arg == "--absence-margin-m") {
      if (!absl::SimpleAtod(value(), &flags.absence_margin_m)) {
        Usage("--absence-margin-m must be a number");
      }
    } else if (arg == "--closure-pose") {
      flags.closure_pose = value();
      if (flags.closure_pose != "metric" && flags.closure_pose != "position") {
        Usage("--closure-pose must be metric or position");
      }
    } else if (arg == "--laser-doubtful-correction-m") {
      if (!absl::SimpleAtod(value(), &flags.laser_doubtful_correction_m) ||
          !(flags.laser_doubtful_correction_m >= 0)) {
        Usage("--laser-doubtful-correction-m must be a non-negative number");
      }
    } else if (arg == "--scan-odometry") {
      flags.scan_odometry = value();
      if (flags.scan_odometry != "on" && flags.scan_odometry != "off") {
        Usage("--scan-odometry must be on or off");
      }
    } else if (arg == "--max-loop-chi2") {
      if (!absl::SimpleAtod(value(), &flags.max_loop_chi2) || !(flags.max_loop_chi2 >= 0)) {
        Usage("--max-loop-chi2 must be a non-negative number");
      }
    } else if (arg == "--help" || arg == "-h") {
      Usage("help");
    } else {
      Usage("unknown flag " + arg);
    }
  }
  if (flags.db.empty()) Usage("--db is required");
  return flags;
}

}  // namespace

int main(int argc, char** argv) {
  const Flags flags = ParseFlags(argc, argv);

  // Block the stop signals in every thread gRPC will start; one thread waits
  // for them synchronously, so shutdown runs in ordinary code, not a handler.
  sigset_t stop_signals;
  sigemptyset(&stop_signals);
  sigaddset(&stop_signals, SIGTERM);
  sigaddset(&stop_signals, SIGINT);
  pthread_sigmask(SIG_BLOCK, &stop_signals, nullptr);

  loopmap::SystemClock clock;
  loopmap::SqliteOptions store_options;
  store_options.clock = &clock;
  store_options.synchronous = flags.sync == "full" ? loopmap::SqliteOptions::Synchronous::kFull
                                                   : loopmap::SqliteOptions::Synchronous::kNormal;
  absl::StatusOr<std::unique_ptr<loopmap::SqliteMapStore>> store =
      loopmap::SqliteMapStore::Open(flags.db, store_options);
  if (!store.ok()) {
    std::fprintf(stderr, "loopmapd: cannot open %s: %s\n", flags.db.c_str(),
                 store.status().ToString().c_str());
    return 1;
  }

  loopmap::MapSessionOptions session_options;
  session_options.max_batch = flags.max_batch;
  session_options.engine.backend = flags.backend == "ceres" ? loopmap::GraphBackend::kCeres
                                   : flags.backend == "incremental"
                                       ? loopmap::GraphBackend::kIncremental
                                       : loopmap::GraphBackend::kRelaxation;
  session_options.engine.validation.uncertain_below_inliers = flags.uncertain_below_inliers;
  session_options.engine.validation.validating_min_inliers = flags.validating_min_inliers;
  session_options.engine.validation.absence_margin_m = flags.absence_margin_m;
  session_options.engine.quarantine.max_loop_chi2 = flags.max_loop_chi2;
  session_options.engine.detection.metric_from_depth = flags.closure_pose == "metric";
  session_options.engine.scan_odometry.enabled = flags.scan_odometry == "on";
  session_options.engine.validation.laser_doubtful_correction_m = flags.laser_doubtful_correction_m;
  auto registry = std::make_unique<loopmap::MapRegistry>(store->get(), session_options, &clock);
  loopmap::MapServiceImpl service(registry.get(), {});

  grpc::EnableDefaultHealthCheckService(true);
  grpc::ServerBuilder builder;
  int port = 0;
  builder.AddListeningPort(flags.listen, grpc::InsecureServerCredentials(), &port);
  builder.RegisterService(&service);
  builder.SetMaxReceiveMessageSize(64 << 20);
  std::unique_ptr<grpc::Server> server = builder.BuildAndStart();
  if (server == nullptr || port == 0) {
    std::fprintf(stderr, "loopmapd: cannot listen on %s\n", flags.listen.c_str());
    return 1;
  }
  const std::string host = flags.listen.substr(0, flags.listen.rfind(':'));
  std::printf("loopmapd listening on %s:%d db=%s\n", host.c_str(), port, flags.db.c_str());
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
