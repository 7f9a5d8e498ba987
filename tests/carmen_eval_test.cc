// The real CARMEN laser logs (intel, aces, freiburg-079) streamed through a
// real loopmapd like a robot: Scan Context retrieval, ICP verification and the
// consistency gate must accept no false closure (> 2 m apart in the corrected
// poses), and close as many true revisits as they can.
#include <cstdio>
#include <cstdlib>
#include <regex>

#include "gtest/gtest.h"
#include "tests/testing/cli_runner.h"
#include "tests/testing/loopmapd_process.h"
#include "tests/testing/temp_dir.h"

namespace loopmap::testing {
namespace {

class CarmenEvalTest : public ::testing::TestWithParam<const char*> {};

TEST_P(CarmenEvalTest, NoFalseClosureThroughTheServer) {
  const char* data = std::getenv("LOOPMAP_DATA");
  const std::filesystem::path log = std::filesystem::path(data ? data : "") / "laser/carmen" /
                                    (std::string(GetParam()) + "-corrected.log.gz");
  if (!std::filesystem::exists(log)) GTEST_SKIP() << "no " << log << " under LOOPMAP_DATA";
  TempDir temp("loopmap-carmen");
  auto server = LoopmapdProcess::Start({.db = temp / "map.db"});
  ASSERT_TRUE(server.ok()) << server.status();
  auto created = RunLoopmap((*server)->address(), {"map", "create", "m"}, temp.path());
  ASSERT_TRUE(created.ok() && created->status.success());
  auto replay = RunLoopmap(
      (*server)->address(),
      {"replay", "--map", "m", "--format", "carmen", "--quiet", log.string()}, temp.path(),
      std::chrono::minutes(10));
  ASSERT_TRUE(replay.ok()) << replay.status();
  ASSERT_TRUE(replay->status.success()) << replay->err;
  std::printf("%s: %s", GetParam(), replay->out.c_str());
  std::smatch m;
  const std::regex closures(R"(closures ([0-9]+)\n)");
  ASSERT_TRUE(std::regex_search(replay->out, m, closures)) << replay->out;
  const int accepted = std::stoi(m[1]);
  if (accepted > 0) {
    ASSERT_TRUE(std::regex_search(replay->out, m,
                                  std::regex(R"(false \(> 2 m apart in truth\): ([0-9]+))")))
        << replay->out;
    EXPECT_EQ(std::stoi(m[1]), 0);
  }
  if (std::string(GetParam()) != "aces") EXPECT_GT(accepted, 50);
}

INSTANTIATE_TEST_SUITE_P(Logs, CarmenEvalTest,
                         ::testing::Values("intel", "aces", "freiburg-079"));

}  // namespace
}  // namespace loopmap::testing
