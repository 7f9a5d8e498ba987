// The closed-loop simulated robot over 20 seeds of world "aliased-near" (two
// parallel corridors painted alike, twins 1.6 m across and 3 m along, so the
// detector is fooled into false closures), against one real loopmapd with
// validation on: the issue 5 "done when" table. Prints it and writes it as
// markdown to <build>/sim_eval_aliased_near.md (and _incremental.md for the
// incremental backend). `make eval` only.
//
// Asserted (the table): every run completes its keyframes and closes
// loops; false closures are proposed in many seeds; none is left in any final
// map (all revoked); every revoked closure is traceable (ListClosures says
// revoked, GetClosure gives the invalidation reason); the map beats raw
// odometry in every run; stretches mostly under Dmax. "None left" holds since
// validation weighs the closure against its absence (absence_margin_m): with
// the paper's 1.25 n x rule alone one false closure of 37 was left (seed 6).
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
    {"false left", "false_closures_left", 0},
    {"true revoked", "true_closures_revoked", 0},
    {"restorations", "restorations", 0},
    {"validation kf", "validation_keyframes", 0},
    {"odom RMSE m", "odometry_rmse_m", 2},
    {"map RMSE m", "map_rmse_m", 2},
    {"max stretch m", "max_stretch_m", 0},
    {"stretches < Dmax", "stretches_under_dmax", 2},
};

// The ids of the closures closures.csv lists as revoked.
std::vector<std::string> RevokedIds(const std::filesystem::path& csv) {
  std::ifstream in(csv);
  std::string line;
  std::vector<std::string> ids;
  std::getline(in, line);  // Header.
  while (std::getline(in, line)) {
    const std::vector<std::string> f = absl::StrSplit(line, ',');
    if (f.size() >= 4 && f[3] == "revoked") ids.push_back(f[0]);
  }
  return ids;
}

// Once per graph backend: the default (ceres) and the incremental smoother,
// whose closed-loop runs must meet the same bounds.
class SimEvalTest : public ::testing::TestWithParam<std::string> {};

INSTANTIATE_TEST_SUITE_P(Backends, SimEvalTest, ::testing::Values("ceres", "incremental"),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           return info.param;
                         });

TEST_P(SimEvalTest, AliasedNearWorldTwentySeeds) {
  TempDir dir("loopmap-sim-eval");
  LoopmapdOptions options;
  options.db = dir / "loopmap.db";
  options.extra_flags = {"--backend", GetParam()};
  absl::StatusOr<std::unique_ptr<LoopmapdProcess>> server = LoopmapdProcess::Start(options);
  ASSERT_TRUE(server.ok()) << server.status();

  std::string table = "| seed |";
  for (const Column& c : kColumns) absl::StrAppend(&table, " ", c.header, " |");
  absl::StrAppend(&table, "\n|---:|");
  for (size_t i = 0; i < std::size(kColumns); ++i) absl::StrAppend(&table, "---:|");
  absl::StrAppend(&table, "\n");
  int runs_with_revocations = 0, false_proposed = 0, runs_with_false = 0, false_left = 0,
      false_revoked = 0, true_revoked = 0, runs_with_false_left = 0, traced = 0;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    const std::string map = absl::StrCat("aliased-near-", seed);
    absl::StatusOr<CommandResult> r =
        testing::RunLoopmap((*server)->address(),
                            {"sim", "--map", map, "--world", "aliased-near", "--seed",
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
    runs_with_false += s.value("false_closures_proposed", 0) > 0;
    false_left += s.value("false_closures_left", 0);
    runs_with_false_left += s.value("false_closures_left", 0) > 0;
    false_revoked += s.value("false_closures_revoked", 0);
    true_revoked += s.value("true_closures_revoked", 0);
    runs_with_revocations += s.value("restorations", 0) > 0;

    // Every restoration traceable: each revoked closure is revoked in
    // ListClosures (closures.csv) and GetClosure says why.
    const std::vector<std::string> revoked = RevokedIds(dir / map / "closures.csv");
    EXPECT_EQ(static_cast<int>(revoked.size()), s.value("closures_revoked", -1)) << "seed " << seed;
    for (const std::string& id : revoked) {
      absl::StatusOr<CommandResult> shown = testing::RunLoopmap(
          (*server)->address(), {"closure", "show", "--map", map, id, "--json"}, dir.path());
      ASSERT_TRUE(shown.ok() && shown->status.success()) << "seed " << seed << " closure " << id;
      const nlohmann::json c = nlohmann::json::parse(shown->out, nullptr, false);
      ASSERT_TRUE(c.is_object()) << shown->out.substr(0, 500);
      EXPECT_EQ(c["closure"].value("state", ""), "revoked") << "seed " << seed << " closure " << id;
      const std::string reason = c["closure"].value("reason", "");
      EXPECT_NE(reason.find("invalidated"), std::string::npos)
          << "seed " << seed << " closure " << id << ": " << reason;
      traced += reason.find("invalidated") != std::string::npos;
    }

    EXPECT_EQ(s.value("keyframes", 0), 150) << "seed " << seed;
    EXPECT_GE(s.value("closures_accepted", 0), 1) << "seed " << seed;
    EXPECT_LT(s.value("map_rmse_m", 1e9), s.value("odometry_rmse_m", 0.0)) << "seed " << seed;
    EXPECT_GE(s.value("stretches_under_dmax", 0.0), 0.5) << "seed " << seed;
  }
  // The world fools the detector: false closures are proposed in many seeds.
  EXPECT_GE(runs_with_false, kSeeds / 4);
  EXPECT_EQ(false_left, 0) << false_left << " false closures left, in " << runs_with_false_left
                           << " runs";
  EXPECT_GE(false_revoked * 10, false_proposed * 9)
      << false_revoked << " of " << false_proposed << " false closures caught";
  const std::string totals = absl::StrFormat(
      "%d runs with restorations; %d false closures proposed (in %d runs), %d revoked, %d left "
      "(in %d runs); %d true closures revoked; %d revoked closures traced to their "
      "invalidation.\n",
      runs_with_revocations, false_proposed, runs_with_false, false_revoked, false_left,
      runs_with_false_left, true_revoked, traced);
  std::printf("closed-loop sim, world aliased-near, backend %s, %d seeds, 150 keyframes each: %s%s",
              GetParam().c_str(), kSeeds, totals.c_str(), table.c_str());
  const std::filesystem::path bin = testing::BinaryPath("loopmap").parent_path();
  const std::string suffix = GetParam() == "ceres" ? "" : "_" + GetParam();
  std::ofstream md(bin.parent_path() / ("sim_eval_aliased_near" + suffix + ".md"), std::ios::trunc);
  md << "# loopmap sim: world aliased-near, seeds 1-" << kSeeds << ", backend " << GetParam()
     << "\n\n"
     << "One loopmapd (default validation: pending below 100 inliers, judged by matches of >= "
        "100; `--backend "
     << GetParam()
     << "`), one fresh map per seed, `loopmap sim "
        "--world aliased-near --seed N` (150 keyframes, 1 m apart). A false closure joins nodes "
        "more than 1.2 m apart in truth (the twins are 1.6 m across); stretches are the "
        "distances driven between accepted closures (start and end included), Dmax = 25 m.\n\n"
     << totals << "\n"
     << table;
  EXPECT_TRUE(md.good());
}

}  // namespace
}  // namespace loopmap
