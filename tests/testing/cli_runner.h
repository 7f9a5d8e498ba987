// RunLoopmap: runs the real `loopmap` CLI to completion and captures what it
// printed, for end-to-end tests of the command line.
#ifndef LOOPMAP_TESTS_TESTING_CLI_RUNNER_H_
#define LOOPMAP_TESTS_TESTING_CLI_RUNNER_H_

#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "tests/testing/child_process.h"
#include "tests/testing/temp_dir.h"

namespace loopmap::testing {

// `loopmap [--server SERVER] ARGS...`; no --server when `server` is empty.
// Output goes through files in `scratch_dir`.
inline absl::StatusOr<CommandResult> RunLoopmap(
    const std::string& server, const std::vector<std::string>& args,
    const std::filesystem::path& scratch_dir,
    std::chrono::milliseconds timeout = std::chrono::seconds(120)) {
  const std::filesystem::path binary = BinaryPath("loopmap");
  if (binary.empty()) {
    return absl::FailedPreconditionError("no bin directory: set LOOPMAP_BIN_DIR");
  }
  std::vector<std::string> argv = {binary.string()};
  if (!server.empty()) {
    argv.push_back("--server");
    argv.push_back(server);
  }
  argv.insert(argv.end(), args.begin(), args.end());
  return RunCommand(argv, scratch_dir, timeout);
}

}  // namespace loopmap::testing

#endif  // LOOPMAP_TESTS_TESTING_CLI_RUNNER_H_
