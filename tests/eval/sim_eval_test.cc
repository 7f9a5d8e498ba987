// The closed-loop simulated robot over 20 seeds of world "aliased" (two
// identical modules side by side, so false closures can be proposed), against
// one real loopmapd: the issue 5 "done when" table. Prints it and writes it
// as markdown to <build>/sim_eval_aliased.md. `make eval` only.
//
// Asserted now (what holds with the current server): every run completes all
// its keyframes, closes loops, ends with a map more accurate than its raw
// odometry and no false closure left, and mostly keeps the distance between
// closures under Dmax. When validation and restoration land, tighten this
// with: false closures proposed in some seeds, caught (revoked) and restored.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "gtest/gtest.h"
#include "nlohmann/json.hpp"
#include "tests/testing/cli_runner.h"
#include "tests/testing/loopmapd_process.h"
#include "tests/testing/temp_dir.h"

namespace loopmap {
namespace {

using ::loopmap::testing::CommandResult;
using ::loopmap::testing::LoopmapdOptions;
using ::loopmap::testing::LoopmapdProcess;
using ::loopmap::testing::TempDir;

constexpr int kSeeds = 20;

// Table columns: summary fields of `loopmap sim`.
struct Column {
  const char* header;
  const char* key;
  int decimals;
};
constexpr Column kColumns[] = {
    {"keyframes", "keyframes", 0},
    {"reach m", "max_reach_m", 1},
    {"accepted", "closures_accepted", 0},
    {"pending", "closures_pending", 0},
    {"revoked", "closures_revoked", 0},
    {"false proposed", "false_closures_proposed", 0},
    {"false revoked", "false_closures_revoked", 0},
    {"true revoked", "true_closures_revoked", 0},
    {"restorations", "restorations", 0},
    {"validation kf", "validation_keyframes", 0},
    {"false left", "false_closures_left", 0},
    {"odom RMSE m", "odometry_rmse_m", 2},
    {"map RMSE m", "map_rmse_m", 2},
    {"max stretch m", "max_stretch_m", 0},
    {"stretches < Dmax", "stretches_under_dmax", 2},
};

TEST(SimEvalTest, AliasedWorldTwentySeeds) {
  TempDir dir("loopmap-sim-eval");
  LoopmapdOptions options;
  options.db = dir / "loopmap.db";
  absl::StatusOr<std::unique_ptr<LoopmapdProcess>> server = LoopmapdProcess::Start(options);
  ASSERT_TRUE(server.ok()) << server.status();

  std::string table = "| seed |";
  for (const Column& c : kColumns) absl::StrAppend(&table, " ", c.header, " |");
  absl::StrAppend(&table, "\n|---:|");
  for (size_t i = 0; i < std::size(kColumns); ++i) absl::StrAppend(&table, "---:|");
  absl::StrAppend(&table, "\n");
  int runs_with_revocations = 0, false_proposed = 0;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    const std::string map = absl::StrCat("aliased-", seed);
    absl::StatusOr<CommandResult> r =
        testing::RunLoopmap((*server)->address(),
                            {"sim", "--map", map, "--world", "aliased", "--seed",
                             absl::StrCat(seed), "--quiet", "--out", (dir / map).string()},
                            dir.path(), std::chrono::minutes(10));
    ASSERT_TRUE(r.ok()) << r.status();
    ASSERT_TRUE(r->status.success()) << "seed " << seed << ": " << r->err;
    const std::vector<std::string> lines = absl::StrSplit(r->out, '\n', absl::SkipEmpty());
    ASSERT_FALSE(lines.empty());
    const nlohmann::json s = nlohmann::json::parse(lines.back(), nullptr, false);
    ASSERT_TRUE(s.is_object()) << lines.back();
    absl::StrAppend(&table, "| ", seed, " |");
    for (const Column& c : kColumns) {
      absl::StrAppendFormat(&table, " %.*f |", c.decimals, s.value(c.key, -1.0));
    }
    absl::StrAppend(&table, "\n");
    false_proposed += s.value("false_closures_proposed", 0);
    runs_with_revocations += s.value("restorations", 0) > 0;

    EXPECT_EQ(s.value("keyframes", 0), 150) << "seed " << seed;
    EXPECT_GE(s.value("closures_accepted", 0), 1) << "seed " << seed;
    EXPECT_EQ(s.value("false_closures_left", -1), 0) << "seed " << seed << ": " << s.dump();
    EXPECT_LT(s.value("map_rmse_m", 1e9), s.value("odometry_rmse_m", 0.0)) << "seed " << seed;
    EXPECT_GE(s.value("stretches_under_dmax", 0.0), 0.5) << "seed " << seed;
  }
  std::printf(
      "closed-loop sim, world aliased, %d seeds, 150 keyframes each: %d runs with restorations, "
      "%d false closures proposed in all\n%s",
      kSeeds, runs_with_revocations, false_proposed, table.c_str());
  const std::filesystem::path bin = testing::BinaryPath("loopmap").parent_path();
  std::ofstream md(bin.parent_path() / "sim_eval_aliased.md", std::ios::trunc);
  md << "# loopmap sim: world aliased, seeds 1-" << kSeeds << "\n\n"
     << "One loopmapd, one fresh map per seed, `loopmap sim --world aliased --seed N` "
        "(150 keyframes, 1 m apart). A false closure joins nodes more than 2 m apart in truth; "
        "stretches are the distances driven between accepted closures (start and end "
        "included), Dmax = 25 m.\n\n"
     << table;
  EXPECT_TRUE(md.good());
}

}  // namespace
}  // namespace loopmap
