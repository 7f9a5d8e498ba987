// Every binary's command line (CLI11; tools/flags.h, server/loopmapd.cc):
// --help exits 0 and lists each flag with its default; an unknown flag and a
// malformed value are errors that name the flag. Nothing runs: each command
// line fails (or prints its help) while parsing, so no server starts and no
// command reaches one (those that would are pointed at a closed port).
//
// The benchmarks are checked when they are built (LOOPMAP_BUILD_BENCH:
// LOOPMAP_FLAGS_TEST_BENCHES is defined).
#include <chrono>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

#include "absl/strings/str_join.h"
#include "absl/strings/str_replace.h"
#include "gtest/gtest.h"
#include "tests/testing/child_process.h"
#include "tests/testing/temp_dir.h"

namespace loopmap {
namespace {

using ::loopmap::testing::CommandResult;

// kAnyDefault: the help shows a default, whatever it is (it depends on the
// environment, e.g. $LOOPMAP_DATA, or is an algorithm's tuning constant
// owned elsewhere). kNoDefault: a switch, a required flag, or one whose
// absence means "none".
constexpr char kAnyDefault[] = "*";
constexpr char kNoDefault[] = "";

struct Flag {
  std::string name;
  std::string default_text;
};

// "@DIR" in an argument is replaced by the test's scratch directory.
struct BinaryCase {
  std::string test_name;
  std::string binary;
  std::vector<std::string> command;  // Subcommand words, e.g. {"map", "create"}.
  std::vector<std::string> valid;    // Arguments that parse (required flags, positionals).
  std::vector<Flag> flags;           // Every flag and positional --help must show.
  // A command line with one malformed (or missing) value, and the flag it
  // must name.
  std::vector<std::string> malformed;
  std::string malformed_flag;
  std::string help_mentions = "";  // Text --help must also show, if any.
};

// Where a server command would go if it ran: a port nobody listens on.
const std::vector<std::string> kNoServer = {"--server", "127.0.0.1:1"};

std::vector<BinaryCase> Cases() {
  const std::vector<Flag> loopmapd_flags = {
      {"--db", kNoDefault},
      {"--listen", "127.0.0.1:50051"},
      {"--max-batch", kAnyDefault},
      {"--sync", "full"},
      {"--backend", "batch"},
      {"--batch-solver", "gauss-newton"},
      {"--uncertain-below-inliers", kAnyDefault},
      {"--validating-min-inliers", kAnyDefault},
      {"--absence-margin-m", kAnyDefault},
      {"--reregister-validated", "off"},
      {"--closure-pose", kAnyDefault},
      {"--scan-odometry", kAnyDefault},
      {"--laser-doubtful-correction-m", kAnyDefault},
      {"--max-loop-chi2", kAnyDefault},
  };
  std::vector<Flag> faulty_flags = loopmapd_flags;
  faulty_flags.push_back({"--crash-at", kNoDefault});
  faulty_flags.push_back({"--crash-after", "0"});

  std::vector<BinaryCase> cases = {
      {"loopmapd",
       "loopmapd",
       {},
       {"--db", "@DIR/never.db", "--listen", "127.0.0.1:0"},
       loopmapd_flags,
       {"--db", "@DIR/never.db", "--listen", "127.0.0.1:0", "--max-batch", "x"},
       "--max-batch"},
      {"faulty_loopmapd",
       "faulty_loopmapd",
       {},
       {"--db", "@DIR/never.db", "--listen", "127.0.0.1:0", "--crash-at", "before_commit"},
       faulty_flags,
       {"--db", "@DIR/never.db", "--listen", "127.0.0.1:0", "--crash-at", "before_commit",
        "--crash-after", "x"},
       "--crash-after"},
      // A command line with a flag missing its value, where no flag takes a
      // number.
      {"loopmap", "loopmap", {}, {}, {{"--server", "127.0.0.1:50051"}}, {"--server"}, "--server"},
      {"loopmap_map_create",
       "loopmap",
       {"map", "create"},
       {"m"},
       {{"NAME", kNoDefault}, {"--framework", kNoDefault}, {"--json", kNoDefault}},
       {"m", "--framework", "x"},
       "--framework"},
      {"loopmap_map_list",
       "loopmap",
       {"map", "list"},
       {},
       {{"--json", kNoDefault}},
       {"--json=maybe"},
       "--json"},
      {"loopmap_map_render",
       "loopmap",
       {"map", "render"},
       {"--map", "m", "--out", "@DIR/never.png"},
       {{"--map", kNoDefault}, {"--out", kNoDefault}, {"--version", "0"}, {"--gt", kNoDefault}},
       {"--map", "m", "--out", "@DIR/never.png", "--version", "x"},
       "--version"},
      {"loopmap_replay",
       "loopmap",
       {"replay"},
       {"--map", "m", "@DIR/no-log"},
       {{"PATH", kNoDefault},
        {"TIMES", kNoDefault},
        {"--map", kNoDefault},
        {"--format", "log"},
        {"--robot", "robot-1"},
        {"--no-panoramic", kNoDefault},
        {"--quiet", kNoDefault},
        {"--out", kNoDefault},
        {"--gt", kNoDefault},
        {"--min-score", "0"},
        {"--odometry-drift", "0"},
        {"--seed", "1"}},
       {"--map", "m", "--format", "carmen", "--odometry-drift", "x", "@DIR/no.log"},
       "--odometry-drift"},
      {"loopmap_import",
       "loopmap",
       {"import"},
       {"--map", "m", "@DIR/no.g2o"},
       {{"FILE", kNoDefault},
        {"--map", kNoDefault},
        {"--robot", "robot-1"},
        {"--quiet", kNoDefault},
        {"--out", kNoDefault}},
       {"--map", "m", "@DIR/no.g2o", "--robot"},
       "--robot"},
      {"loopmap_graph",
       "loopmap",
       {"graph"},
       {"--map", "m"},
       {{"--map", kNoDefault}, {"--version", "0"}, {"--json", kNoDefault}, {"--g2o", kNoDefault}},
       {"--map", "m", "--version", "1.5"},
       "--version"},
      {"loopmap_versions",
       "loopmap",
       {"versions"},
       {"--map", "m"},
       {{"--map", kNoDefault}, {"--json", kNoDefault}},
       {"--map"},
       "--map"},
      {"loopmap_diff",
       "loopmap",
       {"diff"},
       {"--map", "m", "1"},
       {{"V1", kNoDefault}, {"V2", "0"}, {"--map", kNoDefault}, {"--json", kNoDefault}},
       {"--map", "m", "1", "head"},
       "V2"},
      {"loopmap_rollback",
       "loopmap",
       {"rollback"},
       {"--map", "m", "--closure", "1"},
       {{"--map", kNoDefault},
        {"--closure", kNoDefault},
        {"--dry-run", kNoDefault},
        {"--operator", kNoDefault},
        {"--reason", kNoDefault},
        {"--json", kNoDefault}},
       {"--map", "m", "--closure", "x"},
       "--closure"},
      {"loopmap_closures",
       "loopmap",
       {"closures"},
       {"--map", "m"},
       {{"--map", kNoDefault}, {"--json", kNoDefault}},
       {"--json", "--map"},
       "--map"},
      {"loopmap_closure_show",
       "loopmap",
       {"closure", "show"},
       {"--map", "m", "1"},
       {{"ID", kNoDefault}, {"--map", kNoDefault}, {"--json", kNoDefault}},
       {"--map", "m", "one"},
       "ID"},
      {"loopmap_navigation",
       "loopmap",
       {"navigation"},
       {"--map", "m", "--robot", "r"},
       {{"--map", kNoDefault}, {"--robot", kNoDefault}, {"--json", kNoDefault}},
       {"--map", "m", "--robot"},
       "--robot"},
      {"loopmap_sim",
       "loopmap",
       {"sim"},
       {"--map", "m", "--out", "@DIR/sim-run"},
       {{"--map", kNoDefault},
        {"--world", "loop"},
        {"--seed", "1"},
        {"--steps", "150"},
        {"--out", "sim-run"},
        {"--robot", "sim-1"},
        {"--quiet", kNoDefault}},
       {"--map", "m", "--out", "@DIR/sim-run", "--steps", "many"},
       "--steps"},
      {"loopmap_simulate",
       "loopmap",
       {"simulate"},
       {"--out", "@DIR/sim"},
       {{"--out", kNoDefault}, {"--world", "loop"}, {"--seed", "1"}},
       {"--out", "@DIR/sim", "--seed", "-1"},
       "--seed"},
      {"loopmap_optimize",
       "loopmap",
       {"optimize"},
       {"@DIR/no.g2o"},
       {{"FILE", kNoDefault},
        {"--gt", kNoDefault},
        {"--json", kNoDefault},
        {"--init", "tree"},
        {"--solver", "gauss-newton"},
        {"--robust", kNoDefault},
        {"-o,--output", kNoDefault},
        {"--picture", kNoDefault}},
       {"@DIR/no.g2o", "--init", "x"},
       "--init"},
      {"loopmap_laser_eval",
       "loopmap_laser_eval",
       {},
       {"--log", "@DIR/no.log"},
       {{"--log", kNoDefault},
        {"--json", kNoDefault},
        {"--png", kNoDefault},
        {"--max-scans", "0"},
        {"--cell", "reach"},
        {"--candidates", kAnyDefault},
        {"--verify", "3"},
        {"--max-range", kAnyDefault},
        {"--min-overlap", kAnyDefault},
        {"--max-residual", kAnyDefault},
        {"--min-condition", kAnyDefault},
        {"--max-correction", kAnyDefault},
        {"--max-distance", "0.35"}},
       {"--log", "@DIR/no.log", "--max-scans", "x"},
       "--max-scans"},
      {"loopmap_image_eval",
       "loopmap_image_eval",
       {},
       {"--dir", "@DIR/no-dataset"},
       {{"--dir", kNoDefault},
        {"--json", kNoDefault},
        {"--png", kNoDefault},
        {"--top_k", "5"},
        {"--exclude_recent", "2"},
        {"--radius", kAnyDefault},
        {"--lookup", "cells"},
        {"--cells", kAnyDefault},
        {"--probe_cells", kAnyDefault},
        {"--min_inliers", kAnyDefault},
        {"--model", kAnyDefault},
        {"--ransac_px", kAnyDefault},
        {"--ratio", kAnyDefault},
        {"--mutual", kAnyDefault}},
       {"--dir", "@DIR/no-dataset", "--top_k", "x"},
       "--top_k"},
      {"loopmap_sim_preview",
       "loopmap_sim_preview",
       {},
       {"@DIR/preview"},
       {{"OUT_DIR", "/tmp/loopmap_sim_preview"}, {"WORLD", "loop"}, {"SEED", "1"}},
       {"@DIR/preview", "loop", "x"},
       "SEED"},
  };
#ifdef LOOPMAP_FLAGS_TEST_BENCHES
  const std::vector<BinaryCase> benches = {
      // On Google Benchmark, with no flags of their own: its --benchmark_*
      // flags pass through (a malformed one is its error), and --help says so.
      {"haar_query_bench",
       "haar_query_bench",
       {},
       {},
       {},
       {"--benchmark_repetitions=x"},
       "--benchmark_repetitions",
       "--benchmark_filter"},
      {"bow_bench",
       "bow_bench",
       {},
       {},
       {},
       {"--benchmark_repetitions=x"},
       "--benchmark_repetitions",
       "--benchmark_filter"},
      {"camera_detection_bench",
       "camera_detection_bench",
       {},
       {"--svg", "@DIR/c.svg"},
       {{"--queries", "200"}, {"--svg", "camera_detection_bench.svg"}},
       {"--svg", "@DIR/c.svg", "--queries", "x"},
       "--queries"},
      {"robust_bench",
       "robust_bench",
       {},
       {},
       {{"--counts", "[10,100,1000]"},
        {"--modes", "[random,local,grouped]"},
        {"--configs", "[incremental,gate+dcs,gate+gnc-tls]"},
        {"--plain-ls", "1"},
        {"--repeat", "1"}},
       {"--counts", "10,x"},
       "--counts"},
      {"robust_graphs_bench",
       "robust_graphs_bench",
       {},
       {},
       {{"--graphs", "all"},
        {"--counts", "[0,1000]"},
        {"--modes", "[random,local,grouped]"},
        {"--repeat", "1"}},
       {"--counts", "0,x"},
       "--counts"},
      {"auth_bench",
       "auth_bench",
       {},
       {},
       {{"--calls", "20000"}, {"--tokens", "1000"}},
       {"--calls", "x"},
       "--calls"},
      {"pose_graph_bench",
       "pose_graph_bench",
       {},
       {},
       {{"--repeats", "5"},
        {"--data", kAnyDefault},
        {"--only", kNoDefault},
        {"--function_tolerance", kAnyDefault},
        {"--threads", "1"}},
       {"--repeats", "x"},
       "--repeats"},
      {"panorama_registration_bench",
       "panorama_registration_bench",
       {},
       {"--svg", "@DIR/p.svg"},
       {{"--pairs", "2000"}, {"--svg", "panorama_registration.svg"}},
       {"--svg", "@DIR/p.svg", "--pairs", "x"},
       "--pairs"},
      {"server_backend_bench",
       "server_backend_bench",
       {},
       {},
       {{"--graph", kNoDefault},
        {"--limit", "0"},
        {"--backends", "[ceres,incremental]"},
        {"--loops-per-keyframe", "0"},
        {"--settle", kAnyDefault},
        {"--settle-variables", kAnyDefault},
        {"--relinearize", kAnyDefault},
        {"--top-budget", kAnyDefault},
        {"--resume", kAnyDefault}},
       {"--limit", "x"},
       "--limit"},
      {"incremental_update_bench",
       "incremental_update_bench",
       {},
       {},
       {{"--graph", kNoDefault},
        {"--max-updates", "0"},
        {"--baseline-every", "1"},
        {"--relinearize-top-budget", kAnyDefault}},
       {"--max-updates", "x"},
       "--max-updates"},
      {"ingest_bench",
       "ingest_bench",
       {},
       {},
       {{"--n", kAnyDefault},
        {"--png_n", kAnyDefault},
        {"--quick", kNoDefault},
        {"--synchronous", "full"}},
       {"--n=x"},
       "--n"},
      {"laser_keyframe_bench",
       "laser_keyframe_bench",
       {},
       {},
       {{"--log", "intel"}, {"--drift", "0"}, {"--seed", "1"}},
       {"--drift", "x"},
       "--drift"},
      {"sqlite_insert_bench",
       "sqlite_insert_bench",
       {},
       {},
       {{"--scale", "1"}, {"--synchronous", "full"}},
       {"--scale=x"},
       "--scale"},
      {"rollback_bench",
       "rollback_bench",
       {},
       {},
       {{"--sizes", "[1000,10000,100000]"}},
       {"--sizes", "1000,x"},
       "--sizes"},
  };
  cases.insert(cases.end(), benches.begin(), benches.end());
#endif
  return cases;
}

// For gtest's messages: the case's name, not its bytes.
void PrintTo(const BinaryCase& c, std::ostream* os) { *os << c.test_name; }

class FlagsTest : public ::testing::TestWithParam<BinaryCase> {
 protected:
  // binary COMMAND... ARGS..., "@DIR" replaced; loopmap's server commands
  // are pointed at a closed port.
  CommandResult Run(const std::vector<std::string>& args) {
    const BinaryCase& c = GetParam();
    std::vector<std::string> argv = {testing::BinaryPath(c.binary).string()};
    if (c.binary == "loopmap") argv.insert(argv.end(), kNoServer.begin(), kNoServer.end());
    argv.insert(argv.end(), c.command.begin(), c.command.end());
    for (const std::string& arg : args) {
      argv.push_back(absl::StrReplaceAll(arg, {{"@DIR", dir_.path().string()}}));
    }
    absl::StatusOr<CommandResult> result =
        testing::RunCommand(argv, dir_.path(), std::chrono::seconds(60));
    EXPECT_TRUE(result.ok()) << result.status();
    if (!result.ok()) return {};
    command_line_ = absl::StrJoin(argv, " ");
    return *std::move(result);
  }

  std::string Describe(const CommandResult& r) const {
    return command_line_ + ": " + r.status.ToString() + "\nstdout:\n" + r.out + "\nstderr:\n" +
           r.err;
  }

  testing::TempDir dir_{"loopmap-flags"};
  std::string command_line_;
};

// The --help line of `flag`: the indented line whose first word is the flag
// (CLI11: "  --name TYPE=DEFAULT  description").
std::string HelpLine(const std::string& help, const std::string& flag) {
  std::istringstream lines(help);
  std::string line;
  while (std::getline(lines, line)) {
    const size_t start = line.find_first_not_of(' ');
    if (start == std::string::npos || start == 0) continue;  // Headings are not indented.
    if (line.substr(start, line.find(' ', start) - start) == flag) return line;
  }
  return "";
}

TEST_P(FlagsTest, HelpListsEveryFlagWithItsDefault) {
  const CommandResult help = Run({"--help"});
  ASSERT_TRUE(help.status.success()) << Describe(help);
  EXPECT_NE(help.out.find(GetParam().help_mentions), std::string::npos) << Describe(help);
  for (const Flag& flag : GetParam().flags) {
    const std::string line = HelpLine(help.out, flag.name);
    ASSERT_FALSE(line.empty()) << flag.name << " is not listed: " << Describe(help);
    if (flag.default_text == kAnyDefault) {
      EXPECT_NE(line.find('='), std::string::npos) << flag.name << " shows no default: " << line;
    } else if (!flag.default_text.empty()) {
      EXPECT_NE(line.find("=" + flag.default_text), std::string::npos)
          << flag.name << " should show the default " << flag.default_text << ": " << line;
    }
  }
}

TEST_P(FlagsTest, AnUnknownFlagIsAnErrorNamingIt) {
  std::vector<std::string> args = GetParam().valid;
  args.push_back("--no-such-flag");
  const CommandResult r = Run(args);
  EXPECT_TRUE(r.status.exited) << Describe(r);
  EXPECT_NE(r.status.code, 0) << Describe(r);
  EXPECT_NE(r.err.find("--no-such-flag"), std::string::npos) << Describe(r);
  EXPECT_EQ(r.out, "") << Describe(r);
}

TEST_P(FlagsTest, AMalformedValueIsAnErrorNamingTheFlag) {
  const BinaryCase& c = GetParam();
  ASSERT_FALSE(c.malformed.empty());
  const CommandResult r = Run(c.malformed);
  EXPECT_TRUE(r.status.exited) << Describe(r);
  EXPECT_NE(r.status.code, 0) << Describe(r);
  EXPECT_NE(r.err.find(c.malformed_flag), std::string::npos) << Describe(r);
  EXPECT_EQ(r.out, "") << Describe(r);
}

INSTANTIATE_TEST_SUITE_P(EveryBinary, FlagsTest, ::testing::ValuesIn(Cases()),
                         [](const ::testing::TestParamInfo<BinaryCase>& info) {
                           return info.param.test_name;
                         });

}  // namespace
}  // namespace loopmap
