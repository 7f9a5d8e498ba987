#include "tests/testing/child_process.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <thread>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "tests/testing/temp_dir.h"

extern char** environ;

namespace loopmap::testing {
namespace {

constexpr std::chrono::milliseconds kPollInterval(10);

ExitStatus Decode(int wait_status) {
  ExitStatus status;
  if (WIFEXITED(wait_status)) {
    status.exited = true;
    status.code = WEXITSTATUS(wait_status);
  } else if (WIFSIGNALED(wait_status)) {
    status.signal = WTERMSIG(wait_status);
  }
  return status;
}

}  // namespace

std::string ExitStatus::ToString() const {
  if (exited) return absl::StrCat("exit code ", code);
  if (signal != 0) return absl::StrCat("killed by signal ", signal, " (", strsignal(signal), ")");
  return "not exited";
}

absl::StatusOr<std::unique_ptr<ChildProcess>> ChildProcess::Spawn(
    const std::vector<std::string>& argv, const std::filesystem::path& stdout_path,
    const std::filesystem::path& stderr_path) {
  if (argv.empty()) return absl::InvalidArgumentError("Spawn: empty argv");
  if (access(argv[0].c_str(), X_OK) != 0) {
    return absl::NotFoundError(absl::StrCat(argv[0], " is not an executable file"));
  }
  // Everything the child touches is prepared before fork(): after it, only
  // async-signal-safe calls until exec.
  std::vector<char*> args;
  for (const std::string& arg : argv) args.push_back(const_cast<char*>(arg.c_str()));
  args.push_back(nullptr);
  const std::string out = stdout_path.string(), err = stderr_path.string();
  const pid_t parent = getpid();
  // Truncated here, before the child exists, so a reader never sees what an
  // earlier process left in the same files.
  for (const std::string& path : {out, err}) {
    const int fd = open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0)
      return absl::UnavailableError(absl::StrCat("open ", path, ": ", std::strerror(errno)));
    close(fd);
  }

  const pid_t pid = fork();
  if (pid < 0) return absl::InternalError(absl::StrCat("fork: ", std::strerror(errno)));
  if (pid == 0) {
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) _exit(127);  // The parent died before prctl.
    // Signals blocked or ignored by the test runner must not leak into the child.
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);
    signal(SIGPIPE, SIG_DFL);
    const int in_fd = open("/dev/null", O_RDONLY);
    const int out_fd = open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err_fd = open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (in_fd < 0 || out_fd < 0 || err_fd < 0) _exit(126);
    dup2(in_fd, 0);
    dup2(out_fd, 1);
    dup2(err_fd, 2);
    execve(args[0], args.data(), environ);
    _exit(127);
  }
  return std::unique_ptr<ChildProcess>(new ChildProcess(pid, stdout_path, stderr_path));
}

ChildProcess::~ChildProcess() { (void)Kill(); }

bool ChildProcess::Reap(bool block) {
  if (exit_) return true;
  int wait_status = 0;
  for (;;) {
    const pid_t r = waitpid(pid_, &wait_status, block ? 0 : WNOHANG);
    if (r == pid_) {
      exit_ = Decode(wait_status);
      return true;
    }
    if (r == 0) return false;
    if (errno == EINTR) continue;
    // ECHILD: someone else reaped it; treat it as gone.
    exit_ = ExitStatus{};
    return true;
  }
}

bool ChildProcess::running() { return !Reap(/*block=*/false); }

absl::Status ChildProcess::Signal(int signal) {
  if (exit_) return absl::FailedPreconditionError("the child has already been reaped");
  if (kill(pid_, signal) != 0) {
    return absl::InternalError(
        absl::StrCat("kill(", pid_, ", ", signal, "): ", std::strerror(errno)));
  }
  return absl::OkStatus();
}

absl::StatusOr<ExitStatus> ChildProcess::Wait(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (!Reap(/*block=*/false)) {
    if (std::chrono::steady_clock::now() >= deadline) {
      return absl::DeadlineExceededError(
          absl::StrFormat("pid %d still running after %d ms", pid_, timeout.count()));
    }
    std::this_thread::sleep_for(kPollInterval);
  }
  return *exit_;
}

absl::Status ChildProcess::Kill() {
  if (exit_) return absl::OkStatus();
  kill(pid_, SIGKILL);
  Reap(/*block=*/true);
  return absl::OkStatus();
}

std::string ChildProcess::ReadStdout() const { return ReadFileOrEmpty(stdout_path_); }
std::string ChildProcess::ReadStderr() const { return ReadFileOrEmpty(stderr_path_); }

absl::StatusOr<std::string> ChildProcess::WaitForOutput(
    Stream stream, const std::function<bool(const std::string&)>& done,
    std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    // Read after checking for exit so the last output of a dead child counts.
    const bool exited = !running();
    std::string text = stream == Stream::kStdout ? ReadStdout() : ReadStderr();
    if (done(text)) return text;
    if (exited) {
      return absl::FailedPreconditionError(
          absl::StrCat("pid ", pid_, " ended (", exit_->ToString(),
                       ") before the expected output; stderr: ", ReadStderr()));
    }
    if (std::chrono::steady_clock::now() >= deadline) {
      return absl::DeadlineExceededError(absl::StrCat(
          "pid ", pid_, ": expected output not seen within ", timeout.count(), " ms; got: ", text));
    }
    std::this_thread::sleep_for(kPollInterval);
  }
}

absl::StatusOr<CommandResult> RunCommand(const std::vector<std::string>& argv,
                                         const std::filesystem::path& scratch_dir,
                                         std::chrono::milliseconds timeout) {
  static std::atomic<int> counter{0};
  const std::string stem = absl::StrCat("cmd-", counter++);
  absl::StatusOr<std::unique_ptr<ChildProcess>> child =
      ChildProcess::Spawn(argv, scratch_dir / (stem + ".stdout"), scratch_dir / (stem + ".stderr"));
  if (!child.ok()) return child.status();
  absl::StatusOr<ExitStatus> status = (*child)->Wait(timeout);
  if (!status.ok()) {
    (void)(*child)->Kill();
    return absl::DeadlineExceededError(absl::StrCat(argv[0], " ", argv.size() > 1 ? argv[1] : "",
                                                    ": ", status.status().message(),
                                                    "; stderr: ", (*child)->ReadStderr()));
  }
  return CommandResult{*status, (*child)->ReadStdout(), (*child)->ReadStderr()};
}

absl::StatusOr<int> UnusedLoopbackPort() {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return absl::InternalError(absl::StrCat("socket: ", std::strerror(errno)));
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  address.sin_port = 0;
  socklen_t length = sizeof(address);
  if (bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)) != 0 ||
      getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length) != 0) {
    const std::string error = std::strerror(errno);
    close(fd);
    return absl::InternalError("bind/getsockname: " + error);
  }
  close(fd);
  return ntohs(address.sin_port);
}

}  // namespace loopmap::testing
