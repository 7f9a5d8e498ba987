// fleet_ingest_bench: a fleet streaming at once. N robots (1, 4, 8, 16), each
// with its own connection and `--per_robot` descriptor keyframes (odometry +
// 1 KiB raw descriptor), over loopback TCP into an in-process loopmapd on
// SQLite: all into ONE map (one writer, the fleet case) and each into a map
// of its own (a writer each), and the same 8 robots one after another into
// one map, the baseline a concurrent fleet must not fall behind. Per run:
// keyframes/s, ack p50/p99, the server's CPU and resident memory; ratios
// against the one-robot run of the same run. Every ack is checked (the
// client counts each robot's acks against what it sent).
//
// Usage: fleet_ingest_bench [--per_robot=N] [--quick]
//   --per_robot: keyframes per robot (default 10000); --quick: 500.
// Prints one JSON document to stdout; progress goes to stderr.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "base/json_number.h"
#include "bench/ingest_client.h"
#include "bench/ingest_run.h"
#include "tools/flags.h"

namespace loopmap::bench {
namespace {

struct Flags {
  int per_robot = 10000;
};

std::optional<int> ParseFleetFlags(int argc, char** argv, Flags& flags) {
  CLI::App app(
      "A fleet streaming at once: N robots into one map and into a map each, against one robot "
      "and against the same robots one after another",
      "fleet_ingest_bench");
  CLI::Option* per_robot =
      app.add_option("--per_robot", flags.per_robot, "descriptor keyframes per robot")
          ->check(AtLeast(10))
          ->capture_default_str();
  bool quick = false;
  app.add_flag("--quick", quick, "a smoke run: --per_robot=500 unless given");
  if (std::optional<int> exit_code = ParseBenchFlags(app, argc, argv)) return exit_code;
  if (quick && per_robot->count() == 0) flags.per_robot = 500;
  return std::nullopt;
}

int Main(int argc, char** argv) {
  Flags flags;
  if (std::optional<int> exit_code = ParseFleetFlags(argc, argv, flags)) return *exit_code;
  // Before any thread exists: the client process must not inherit gRPC state.
  absl::StatusOr<std::unique_ptr<IngestClient>> client = IngestClient::Fork();
  if (!client.ok()) Die(client.status().ToString());
  const auto start = std::chrono::steady_clock::now();
  const std::string load_start = FirstLine("/proc/loadavg");
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / absl::StrFormat("fleet_ingest_bench.%d", getpid());
  std::filesystem::create_directories(dir);
  int file_number = 0;
  auto fresh_file = [&] { return (dir / absl::StrCat("db", file_number++, ".sqlite")).string(); };

  std::vector<IngestRun> runs;
  for (int robots : {1, 4, 8, 16}) {
    for (bool one_map : {true, false}) {
      if (robots == 1 && !one_map) continue;  // The same run.
      IngestRun run;
      run.streams = robots;
      run.keyframes = robots * flags.per_robot;
      run.one_map = one_map;
      runs.push_back(run);
    }
  }
  IngestRun sequential;
  sequential.streams = 8;
  sequential.keyframes = 8 * flags.per_robot;
  sequential.one_map = true;
  sequential.one_after_another = true;
  runs.push_back(sequential);

  std::fprintf(stderr, "fleet_ingest_bench: %zu runs of %d keyframes per robot\n", runs.size(),
               flags.per_robot);
  std::vector<IngestResult> results;
  bool all_ok = true;
  for (const IngestRun& run : runs) {
    std::fprintf(stderr, "  %d robots, %s%s\n", run.streams, run.one_map ? "one map" : "a map each",
                 run.one_after_another ? ", one after another" : "");
    results.push_back(RunIngest(**client, run, fresh_file(), /*full_sync=*/true));
    all_ok = all_ok && results.back().client.ok;
  }
  std::filesystem::remove_all(dir);

  const IngestResult& single = results.front();
  auto find = [&](int robots, bool one_map, bool sequential_run) -> const IngestResult& {
    for (const IngestResult& r : results) {
      if (r.run.streams == robots && r.run.one_map == one_map &&
          r.run.one_after_another == sequential_run) {
        return r;
      }
    }
    Die("no such run");
  };
  nlohmann::ordered_json ratios = nlohmann::ordered_json::object();
  for (int robots : {4, 8, 16}) {
    const IngestResult& one = find(robots, true, false);
    const IngestResult& each = find(robots, false, false);
    ratios[absl::StrCat(robots, "_robots")] = {
        {"one_map_vs_one_robot_keyframes_per_s",
         JsonNumber(one.keyframes_per_s() / single.keyframes_per_s())},
        {"a_map_each_vs_one_robot_keyframes_per_s",
         JsonNumber(each.keyframes_per_s() / single.keyframes_per_s())},
        {"one_map_p99_vs_one_robot",
         JsonNumber(one.client.latency_p99_ms / single.client.latency_p99_ms)}};
  }
  const IngestResult& concurrent8 = find(8, true, false);
  const IngestResult& sequential8 = find(8, true, true);
  ratios["8_robots_at_once_vs_one_after_another_wall"] =
      JsonNumber(concurrent8.client.wall_s / sequential8.client.wall_s);
  nlohmann::ordered_json json_runs = nlohmann::ordered_json::array();
  for (const IngestResult& r : results) json_runs.push_back(ToJson(r));
  const nlohmann::ordered_json out = {
      {"benchmark", "fleet_ingest"},
      {"ok", all_ok},
      {"machine", MachineJson(load_start)},
      {"config",
       {{"keyframes_per_robot", flags.per_robot},
        {"kind", "descriptor_1KiB"},
        {"synchronous", "FULL"},
        {"max_batch", 256},
        {"transport", "gRPC over TCP 127.0.0.1, one connection per robot"},
        {"server_rss", "VmRSS of the bench process (the in-process server) after each run"}}},
      {"runs", json_runs},
      {"ratios", ratios},
      {"eight_at_once_no_later_than_one_after_another",
       concurrent8.client.wall_s <= sequential8.client.wall_s},
      {"total_seconds",
       JsonNumber(
           std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count())}};
  std::printf("%s\n", DumpJson(out, 2).c_str());
  return all_ok ? 0 : 1;
}

}  // namespace
}  // namespace loopmap::bench

int main(int argc, char** argv) { return loopmap::bench::Main(argc, argv); }
