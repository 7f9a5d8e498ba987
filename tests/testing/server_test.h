// ServerTest: a gtest fixture with a real loopmapd on 127.0.0.1 (a fresh
// database in a temporary directory per test) and the loopmap CLI pointed
// at it, for integration tests that drive the server as a user would.
#ifndef LOOPMAP_TESTS_TESTING_SERVER_TEST_H_
#define LOOPMAP_TESTS_TESTING_SERVER_TEST_H_

#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "gtest/gtest.h"
#include "tests/testing/cli_runner.h"
#include "tests/testing/loopmapd_process.h"
#include "tests/testing/temp_dir.h"

namespace loopmap::testing {

class ServerTest : public ::testing::Test {
 protected:
  explicit ServerTest(const std::string& prefix) : dir_(prefix) {}

  void SetUp() override {
    LoopmapdOptions options;
    options.db = dir_ / "loopmap.db";
    absl::StatusOr<std::unique_ptr<LoopmapdProcess>> server = LoopmapdProcess::Start(options);
    ASSERT_TRUE(server.ok()) << server.status();
    server_ = *std::move(server);
  }

  // Runs `loopmap --server ADDR args...` to completion; an empty result (and
  // a test failure) if it could not be run at all.
  CommandResult Run(const std::vector<std::string>& args) {
    absl::StatusOr<CommandResult> r = RunLoopmap(server_->address(), args, dir_.path());
    EXPECT_TRUE(r.ok()) << r.status();
    return r.ok() ? *r : CommandResult{};
  }

  // Writes `text` to `name` in the test's directory; returns its path.
  std::string WriteFile(const std::string& name, const std::string& text) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  }

  TempDir dir_;
  std::unique_ptr<LoopmapdProcess> server_;
};

}  // namespace loopmap::testing

#endif  // LOOPMAP_TESTS_TESTING_SERVER_TEST_H_
