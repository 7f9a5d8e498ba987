#include "tests/testing/loopmapd_process.h"

#include <signal.h>

#include <algorithm>
#include <fstream>
#include <sstream>
#include <thread>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "health.grpc.pb.h"
#include "tests/testing/temp_dir.h"

namespace loopmap::testing {
namespace {

constexpr char kListeningPrefix[] = "loopmapd listening on ";
constexpr char kHttpPrefix[] = "loopmapd http on ";

// The port from the line "PREFIX HOST:PORT ...\n" (by default the gRPC one,
// "loopmapd listening on HOST:PORT db=PATH ..."), or 0 while the line is
// incomplete.
int ParsePort(const std::string& out, const std::string& prefix = kListeningPrefix) {
  const size_t start = out.find(prefix);
  if (start == std::string::npos) return 0;
  const size_t end_of_line = out.find('\n', start);
  if (end_of_line == std::string::npos) return 0;
  const std::string line = out.substr(start + prefix.size(), end_of_line - start - prefix.size());
  const std::string host_port = line.substr(0, line.find(' '));
  const size_t colon = host_port.rfind(':');
  int port = 0;
  if (colon == std::string::npos || !absl::SimpleAtoi(host_port.substr(colon + 1), &port)) {
    return 0;
  }
  return port;
}

}  // namespace

absl::Status WaitUntilServing(const std::shared_ptr<grpc::Channel>& channel,
                              std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::system_clock::now() + timeout;
  std::unique_ptr<grpc::health::v1::Health::Stub> stub = grpc::health::v1::Health::NewStub(channel);
  std::string last = "no answer";
  while (std::chrono::system_clock::now() < deadline) {
    if (!channel->WaitForConnected(
            std::min(deadline, std::chrono::system_clock::now() + std::chrono::seconds(1)))) {
      last = "not connected";
      continue;
    }
    grpc::ClientContext context;
    context.set_deadline(
        std::min(deadline, std::chrono::system_clock::now() + std::chrono::seconds(5)));
    grpc::health::v1::HealthCheckRequest request;
    grpc::health::v1::HealthCheckResponse response;
    const grpc::Status status = stub->Check(&context, request, &response);
    if (status.ok() && response.status() == grpc::health::v1::HealthCheckResponse::SERVING) {
      return absl::OkStatus();
    }
    last = status.ok()
               ? absl::StrCat("status ", response.status())
               : absl::StrCat("rpc error ", status.error_code(), ": ", status.error_message());
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return absl::DeadlineExceededError(
      absl::StrCat("health check not SERVING within ", timeout.count(), " ms: ", last));
}

absl::StatusOr<std::unique_ptr<LoopmapdProcess>> LoopmapdProcess::Start(LoopmapdOptions options) {
  if (options.binary.empty()) options.binary = BinaryPath("loopmapd");
  if (options.binary.empty()) {
    return absl::FailedPreconditionError("no bin directory: set LOOPMAP_BIN_DIR");
  }
  if (options.db.empty()) return absl::InvalidArgumentError("LoopmapdOptions.db is required");
  if (options.log_dir.empty()) options.log_dir = options.db.parent_path();
  std::unique_ptr<LoopmapdProcess> process(new LoopmapdProcess(std::move(options)));
  if (absl::Status status = process->Launch(); !status.ok()) return status;
  return process;
}

LoopmapdProcess::~LoopmapdProcess() {
  if (child_ != nullptr) (void)child_->Kill();
}

absl::Status LoopmapdProcess::Launch() {
  ++runs_;
  std::vector<std::string> argv = {options_.binary.string(), "--db", options_.db.string(),
                                   "--listen", "127.0.0.1:0"};
  if (!options_.auth) argv.push_back("--no-auth");
  argv.insert(argv.end(), options_.extra_flags.begin(), options_.extra_flags.end());
  // Named after the database so servers sharing a log directory never share
  // (and misread) each other's files.
  const std::string stem = absl::StrCat(options_.db.filename().string(), ".loopmapd.", runs_);
  absl::StatusOr<std::unique_ptr<ChildProcess>> child = ChildProcess::Spawn(
      argv, options_.log_dir / (stem + ".stdout"), options_.log_dir / (stem + ".stderr"));
  if (!child.ok()) return child.status();
  child_ = *std::move(child);
  absl::StatusOr<std::string> out = child_->WaitForOutput(
      ChildProcess::Stream::kStdout,
      [http = HasHttp()](const std::string& text) {
        return ParsePort(text) != 0 && (!http || ParsePort(text, kHttpPrefix) != 0);
      },
      options_.startup_timeout);
  if (!out.ok()) {
    (void)child_->Kill();
    return absl::Status(out.status().code(), absl::StrCat("loopmapd did not announce its port: ",
                                                          out.status().message()));
  }
  port_ = ParsePort(*out);
  http_port_ = HasHttp() ? ParsePort(*out, kHttpPrefix) : 0;
  address_ = absl::StrCat("127.0.0.1:", port_);
  if (absl::Status serving = WaitUntilServing(NewChannel(), options_.startup_timeout);
      !serving.ok()) {
    (void)child_->Kill();
    return absl::Status(serving.code(),
                        absl::StrCat("loopmapd on ", address_, ": ", serving.message(),
                                     "; stderr: ", child_->ReadStderr()));
  }
  return absl::OkStatus();
}

std::shared_ptr<grpc::Channel> LoopmapdProcess::NewChannel() const {
  grpc::ChannelArguments args;
  args.SetMaxReceiveMessageSize(64 << 20);
  args.SetMaxSendMessageSize(64 << 20);
  // A fresh channel per caller: no subchannel sharing with a dead run.
  args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
  if (options_.tls_ca.empty()) {
    return grpc::CreateCustomChannel(address_, grpc::InsecureChannelCredentials(), args);
  }
  std::ifstream ca(options_.tls_ca);
  std::ostringstream pem;
  pem << ca.rdbuf();
  grpc::SslCredentialsOptions tls;
  tls.pem_root_certs = pem.str();
  return grpc::CreateCustomChannel(address_, grpc::SslCredentials(tls), args);
}

bool LoopmapdProcess::HasHttp() const {
  return std::find(options_.extra_flags.begin(), options_.extra_flags.end(), "--http") !=
         options_.extra_flags.end();
}

std::string LoopmapdProcess::AdminToken() const {
  std::ifstream in(options_.db.string() + ".admin-token");
  std::string secret;
  std::getline(in, secret);
  return secret;
}

absl::Status LoopmapdProcess::Kill() { return child_->Kill(); }

absl::Status LoopmapdProcess::SendTerminate() { return child_->Signal(SIGTERM); }

absl::StatusOr<ExitStatus> LoopmapdProcess::Terminate(std::chrono::milliseconds timeout) {
  if (absl::Status status = child_->Signal(SIGTERM); !status.ok()) return status;
  return child_->Wait(timeout);
}

absl::StatusOr<ExitStatus> LoopmapdProcess::Wait(std::chrono::milliseconds timeout) {
  return child_->Wait(timeout);
}

absl::Status LoopmapdProcess::Restart() {
  if (child_->running()) {
    return absl::FailedPreconditionError("Restart: the previous loopmapd is still running");
  }
  return Launch();
}

}  // namespace loopmap::testing
