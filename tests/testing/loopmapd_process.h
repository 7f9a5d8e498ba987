// LoopmapdProcess: the real `loopmapd` binary on a test's database, listening
// on a free loopback port, for integration tests that kill, stop and restart
// the server.
//
// Start() runs `loopmapd --db DB --listen 127.0.0.1:0 [--no-auth]`, reads the port from
// its "loopmapd listening on HOST:PORT db=PATH" line and returns only once the
// standard gRPC health service answers SERVING. Restart() starts a new process
// on the same database (on a new port). Each run's stdout/stderr go to
// numbered files in the log directory. The destructor SIGKILLs a server still
// running.
//
// Thread-safety: none; use from the test's main thread (see ChildProcess).
#ifndef LOOPMAP_TESTS_TESTING_LOOPMAPD_PROCESS_H_
#define LOOPMAP_TESTS_TESTING_LOOPMAPD_PROCESS_H_

#include <chrono>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "grpcpp/grpcpp.h"
#include "tests/testing/child_process.h"

namespace loopmap::testing {

struct LoopmapdOptions {
  std::filesystem::path binary;   // Default: BinaryPath("loopmapd").
  std::filesystem::path db;       // Required.
  std::filesystem::path log_dir;  // Default: the database's directory.
  std::vector<std::string> extra_flags;
  // Off (--no-auth) unless a test is about access control: the other tests
  // exercise other features on loopback, where --no-auth is allowed.
  bool auth = false;
  // With --tls-cert/--tls-key among extra_flags: the CA every channel trusts.
  std::filesystem::path tls_ca;
  // Generous: a loaded 2-core machine may take seconds to start a process.
  std::chrono::milliseconds startup_timeout{60'000};
};

class LoopmapdProcess {
 public:
  static absl::StatusOr<std::unique_ptr<LoopmapdProcess>> Start(LoopmapdOptions options);
  ~LoopmapdProcess();

  // "127.0.0.1:PORT" of the current run.
  const std::string& address() const { return address_; }
  int port() const { return port_; }
  // The --http port of the current run ("--http", "127.0.0.1:0" among
  // extra_flags); 0 without --http.
  int http_port() const { return http_port_; }
  pid_t pid() const { return child_->pid(); }
  bool running() { return child_->running(); }
  // A new channel to the current run, with loopmap's message size limits.
  std::shared_ptr<grpc::Channel> NewChannel() const;

  // SIGKILL, then reap: the crash the durability contract is about.
  absl::Status Kill();
  // Sends SIGTERM without waiting.
  absl::Status SendTerminate();
  // SIGTERM, then waits up to `timeout` for the exit status.
  absl::StatusOr<ExitStatus> Terminate(std::chrono::milliseconds timeout);
  absl::StatusOr<ExitStatus> Wait(std::chrono::milliseconds timeout);
  // Starts a fresh process on the same database; the previous one must have
  // ended (Kill/Terminate) first.
  absl::Status Restart();

  // The first admin token's secret (DB.admin-token, written on the first
  // start with auth on); empty when there is none.
  std::string AdminToken() const;

  std::string ReadStdout() const { return child_->ReadStdout(); }
  std::string ReadStderr() const { return child_->ReadStderr(); }
  int runs() const { return runs_; }

 private:
  explicit LoopmapdProcess(LoopmapdOptions options) : options_(std::move(options)) {}
  absl::Status Launch();

  LoopmapdOptions options_;
  std::unique_ptr<ChildProcess> child_;
  std::string address_;
  bool HasHttp() const;

  int port_ = 0;
  int http_port_ = 0;
  int runs_ = 0;
};

// Calls grpc.health.v1.Health/Check("") until it answers SERVING or
// `timeout` passes.
absl::Status WaitUntilServing(const std::shared_ptr<grpc::Channel>& channel,
                              std::chrono::milliseconds timeout);

}  // namespace loopmap::testing

#endif  // LOOPMAP_TESTS_TESTING_LOOPMAPD_PROCESS_H_
