// RunLoopmap: runs the real `loopmap` CLI to completion and captures what it
// printed, for end-to-end tests of the command line. NumberIn reads one
// figure out of what it printed.
#ifndef LOOPMAP_TESTS_TESTING_CLI_RUNNER_H_
#define LOOPMAP_TESTS_TESTING_CLI_RUNNER_H_

#include <chrono>
#include <filesystem>
#include <regex>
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

// The first capture group of `pattern`'s first match in `text`, as a number;
// -1 when it does not match (the figures read this way are never negative).
inline double NumberIn(const std::string& text, const std::string& pattern) {
  std::smatch m;
  if (!std::regex_search(text, m, std::regex(pattern))) return -1.0;
  return std::stod(m[1]);
}

}  // namespace loopmap::testing

#endif  // LOOPMAP_TESTS_TESTING_CLI_RUNNER_H_
