// ChildProcess: a real program started by the test, with its stdout and stderr
// captured in files so they can be read while it runs and after it exits.
//
// The child is started with fork/exec and PR_SET_PDEATHSIG = SIGKILL, so it
// dies with the thread that started it even if the test crashes; start
// children from the test's main thread. The destructor SIGKILLs and reaps a
// child that is still running: a test never leaves processes behind.
//
// Thread-safety: none; one thread owns a ChildProcess (Signal() alone may be
// called from another thread while the owner is not reaping).
#ifndef LOOPMAP_TESTS_TESTING_CHILD_PROCESS_H_
#define LOOPMAP_TESTS_TESTING_CHILD_PROCESS_H_

#include <sys/types.h>

#include <chrono>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace loopmap::testing {

// How a child ended: exited with `code`, or killed by `signal`.
struct ExitStatus {
  bool exited = false;
  int code = -1;
  int signal = 0;

  bool success() const { return exited && code == 0; }
  std::string ToString() const;
};

class ChildProcess {
 public:
  // Starts argv[0] (a path, not searched in $PATH) with stdin from /dev/null
  // and stdout/stderr truncated into the given files.
  static absl::StatusOr<std::unique_ptr<ChildProcess>> Spawn(
      const std::vector<std::string>& argv, const std::filesystem::path& stdout_path,
      const std::filesystem::path& stderr_path);
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  pid_t pid() const { return pid_; }
  // Reaps the child if it has exited.
  bool running();
  // The exit status once reaped.
  const std::optional<ExitStatus>& exit_status() const { return exit_; }

  absl::Status Signal(int signal);
  // Waits up to `timeout` for the child to exit; DEADLINE_EXCEEDED otherwise
  // (the child is left running).
  absl::StatusOr<ExitStatus> Wait(std::chrono::milliseconds timeout);
  // SIGKILL, then reap. OK if the child had already exited.
  absl::Status Kill();

  std::string ReadStdout() const;
  std::string ReadStderr() const;

  // Polls the child's stdout or stderr until `done` holds for its content;
  // returns that content. FAILED_PRECONDITION if the child exits first (with
  // its stderr in the message), DEADLINE_EXCEEDED after `timeout`.
  enum class Stream { kStdout, kStderr };
  absl::StatusOr<std::string> WaitForOutput(Stream stream,
                                            const std::function<bool(const std::string&)>& done,
                                            std::chrono::milliseconds timeout);

 private:
  ChildProcess(pid_t pid, std::filesystem::path stdout_path, std::filesystem::path stderr_path)
      : pid_(pid), stdout_path_(std::move(stdout_path)), stderr_path_(std::move(stderr_path)) {}
  bool Reap(bool block);

  pid_t pid_;
  std::filesystem::path stdout_path_;
  std::filesystem::path stderr_path_;
  std::optional<ExitStatus> exit_;
};

// What a finished command printed and how it ended.
struct CommandResult {
  ExitStatus status;
  std::string out;
  std::string err;
};

// Runs argv to completion (SIGKILL after `timeout`, reported as
// DEADLINE_EXCEEDED), capturing its output through files in `scratch_dir`.
absl::StatusOr<CommandResult> RunCommand(const std::vector<std::string>& argv,
                                         const std::filesystem::path& scratch_dir,
                                         std::chrono::milliseconds timeout);

// A loopback TCP port that was free a moment ago (bound, then closed), for
// "nothing listens here" tests.
absl::StatusOr<int> UnusedLoopbackPort();

}  // namespace loopmap::testing

#endif  // LOOPMAP_TESTS_TESTING_CHILD_PROCESS_H_
