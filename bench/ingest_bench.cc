// ingest_bench: keyframes/s through gRPC into SQLite with durable acks, beside
// raw SQLite inserts of the same rows, in the same run on the same disk.
//
// Per configuration a fresh loopmapd is assembled in this process (see
// ingest_server.h; SQLite file in a temp dir, synchronous=FULL by default),
// and a forked client process (ingest_client.h) streams keyframes over real
// loopback TCP, one connection and one map per stream, and times each ack.
// Because the client is another process, getrusage(RUSAGE_SELF) here is the
// server's CPU: "keyframes per server core-second" = keyframes / server CPU s.
//
//   descriptor_1KiB keyframes (odometry + 1 KiB raw_descriptor, no image) at
//     max_batch 1, 16, 256, with 1 and 4 streams, and one run at client
//     window 1 (send, wait for the ack) for the unloaded ack latency and one
//     at window 512 (latency under load with a bounded client);
//   panorama_png_320x64 keyframes (decode, ORB, Haar, detection, relaxation);
//   baselines: raw SQLite, 1 KiB BLOB rows, WAL, at 100 rows per transaction
//     and 1 row per fsync-ed transaction, before and after the ingest runs;
//   stages: the same server work without gRPC, one thread (ingest_stages.h).
// Prints one JSON document to stdout; progress goes to stderr.
//
// Usage: ingest_bench [--n=N] [--png_n=N] [--quick] [--synchronous=full|normal]
//   --n: descriptor keyframes per run (default 20000; runs bounded by one
//   fsync per keyframe, max_batch 1 or client window 1, use n/20); --png_n: panorama
//   keyframes per run (default 500); --quick: a smoke run (n=600, png_n=60).
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/strip.h"
#include "base/json_number.h"
#include "bench/ingest_baseline.h"
#include "bench/ingest_client.h"
#include "bench/ingest_run.h"
#include "bench/ingest_server.h"
#include "bench/ingest_stages.h"
#include "tools/flags.h"

namespace loopmap::bench {
namespace {

constexpr double kAimKeyframesPerCoreSecond = 10000.0;

struct Flags {
  int n = 20000;
  int png_n = 500;
  bool full_sync = true;
};

nlohmann::ordered_json ToJson(const BaselineResult& b, const char* when) {
  return {{"name", "raw_sqlite_1KiB_blob"},   {"when", when},
          {"rows_per_txn", b.rows_per_txn},   {"rows", b.rows},
          {"seconds", JsonNumber(b.seconds)}, {"rows_per_s", JsonNumber(b.rows_per_s())}};
}

nlohmann::ordered_json ToJson(KeyframeKind kind, const StageCosts& s) {
  auto stage = [](const StageCost& c) -> nlohmann::ordered_json {
    return {{"cpu_us", JsonNumber(c.cpu_us_per_keyframe)},
            {"wall_us", JsonNumber(c.wall_us_per_keyframe)}};
  };
  const double cpu = s.proto.cpu_us_per_keyframe + s.prepare.cpu_us_per_keyframe +
                     s.engine.cpu_us_per_keyframe + s.commit.cpu_us_per_keyframe;
  return {{"kind", KindName(kind)},
          {"keyframes", s.keyframes},
          {"commit_batch", s.batch},
          {"per_keyframe",
           {{"proto", stage(s.proto)},
            {"prepare", stage(s.prepare)},
            {"engine", stage(s.engine)},
            {"commit", stage(s.commit)}}},
          {"cpu_us_sum", JsonNumber(cpu)},
          {"keyframes_per_core_s_without_grpc", JsonNumber(1e6 / cpu)}};
}

// The exit code when the command line says not to run (--help, a usage
// error).
std::optional<int> ParseIngestFlags(int argc, char** argv, Flags& flags) {
  CLI::App app(
      "End-to-end ingest: an in-process loopmapd (gRPC + SQLite) fed by a forked client over "
      "loopback TCP, beside raw SQLite inserts of the same rows",
      "ingest_bench");
  CLI::Option* n =
      app.add_option("--n", flags.n, "descriptor keyframes per run (fsync-bound runs use n/20)")
          ->check(AtLeast(40))
          ->capture_default_str();
  CLI::Option* png_n = app.add_option("--png_n", flags.png_n, "panorama keyframes per run")
                           ->check(AtLeast(4))
                           ->capture_default_str();
  bool quick = false;
  app.add_flag("--quick", quick, "a smoke run: --n=600 --png_n=60 unless given");
  AddChoice(app, "--synchronous", flags.full_sync, {{"full", true}, {"normal", false}},
            "SQLite synchronous mode of the server and the baselines");
  // bench/run_all.sh passes Google Benchmark flags; this prints JSON anyway.
  if (std::optional<int> exit_code = ParseBenchFlags(app, argc, argv)) return exit_code;
  if (quick && n->count() == 0) flags.n = 600;
  if (quick && png_n->count() == 0) flags.png_n = 60;
  return std::nullopt;
}

int Main(int argc, char** argv) {
  Flags parsed;
  if (std::optional<int> exit_code = ParseIngestFlags(argc, argv, parsed)) return *exit_code;
  const Flags flags = parsed;
  const std::string load_start = FirstLine("/proc/loadavg");
  // Before any thread exists: the client process must not inherit gRPC state.
  absl::StatusOr<std::unique_ptr<IngestClient>> client = IngestClient::Fork();
  if (!client.ok()) Die(client.status().ToString());
  const auto start = std::chrono::steady_clock::now();

  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / absl::StrFormat("ingest_bench.%d", getpid());
  std::filesystem::create_directories(dir);
  int file_number = 0;
  auto fresh_file = [&] { return (dir / absl::StrCat("db", file_number++, ".sqlite")).string(); };
  auto baselines = [&](const char* when) {
    std::vector<BaselineResult> results;
    // As many rows as the ingest runs with the same commit pattern.
    for (auto [per_txn, rows] : {std::pair(100, flags.n), std::pair(1, flags.n / 20)}) {
      absl::StatusOr<BaselineResult> r =
          RawSqliteInsert(fresh_file(), flags.full_sync, per_txn, rows);
      if (!r.ok()) Die(r.status().ToString());
      std::fprintf(stderr, "  raw sqlite %d rows/txn (%s): %.0f rows/s\n", per_txn, when,
                   r->rows_per_s());
      results.push_back(*r);
    }
    return results;
  };

  std::fprintf(stderr, "ingest_bench: baselines\n");
  const std::vector<BaselineResult> before = baselines("before");

  std::vector<IngestRun> runs;
  for (int streams : {1, 4}) {
    for (int batch : {1, 16, 256}) {
      runs.push_back(
          {KeyframeKind::kDescriptor, batch, streams, 0, batch == 1 ? flags.n / 20 : flags.n});
    }
  }
  runs.push_back({KeyframeKind::kDescriptor, 256, 1, 1, flags.n / 20});
  // A robot that caps what it has in flight bounds its ack latency under load.
  runs.push_back({KeyframeKind::kDescriptor, 256, 1, 512, flags.n});
  runs.push_back({KeyframeKind::kPanorama, 256, 1, 0, flags.png_n});
  runs.push_back({KeyframeKind::kPanorama, 256, 4, 0, flags.png_n});
  std::fprintf(stderr, "ingest_bench: %zu ingest runs\n", runs.size());
  std::vector<IngestResult> results;
  for (const IngestRun& run : runs) {
    results.push_back(RunIngest(**client, run, fresh_file(), flags.full_sync));
  }

  std::fprintf(stderr, "ingest_bench: stages without gRPC\n");
  nlohmann::ordered_json stages = nlohmann::ordered_json::array();
  for (auto [kind, n] : {std::pair(KeyframeKind::kDescriptor, flags.n),
                         std::pair(KeyframeKind::kPanorama, flags.png_n)}) {
    const Workload workload(kind);
    absl::StatusOr<StageCosts> costs = MeasureStages(
        workload, n, 256, fresh_file(),
        flags.full_sync ? SqliteOptions::Synchronous::kFull : SqliteOptions::Synchronous::kNormal);
    if (!costs.ok()) Die(costs.status().ToString());
    stages.push_back(ToJson(kind, *costs));
  }
  const std::vector<BaselineResult> after = baselines("after");
  std::filesystem::remove_all(dir);

  // Ratios against the better of the two baseline measurements of each kind.
  const double raw_100 = std::max(before[0].rows_per_s(), after[0].rows_per_s());
  const double raw_1 = std::max(before[1].rows_per_s(), after[1].rows_per_s());
  auto find = [&](KeyframeKind kind, int batch, int streams) -> const IngestResult& {
    for (const IngestResult& r : results) {
      if (r.run.kind == kind && r.run.max_batch == batch && r.run.streams == streams &&
          r.run.window == 0) {
        return r;
      }
    }
    Die("no such run");
  };
  const IngestResult& b256 = find(KeyframeKind::kDescriptor, 256, 1);
  const IngestResult& b1 = find(KeyframeKind::kDescriptor, 1, 1);
  double best_per_core = 0.0;
  bool all_ok = true;
  for (const IngestResult& r : results) {
    all_ok = all_ok && r.client.ok;
    if (r.run.kind == KeyframeKind::kDescriptor && r.run.window == 0) {
      best_per_core = std::max(best_per_core, r.keyframes_per_core_s());
    }
  }

  nlohmann::ordered_json baseline_json = nlohmann::ordered_json::array();
  nlohmann::ordered_json ingest_json = nlohmann::ordered_json::array();
  for (const BaselineResult& b : before) baseline_json.push_back(ToJson(b, "before"));
  for (const BaselineResult& b : after) baseline_json.push_back(ToJson(b, "after"));
  for (const IngestResult& r : results) ingest_json.push_back(ToJson(r));
  nlohmann::ordered_json machine = MachineJson(load_start);
  machine["tmp_dir"] = dir.parent_path().string();
  const nlohmann::ordered_json config = {
      {"synchronous", flags.full_sync ? "FULL" : "NORMAL"},
      {"journal_mode", "WAL"},
      {"descriptor_bytes", Workload::kDescriptorBytes},
      {"descriptor_keyframes", flags.n},
      {"panorama_keyframes", flags.png_n},
      {"panorama_mean_png_bytes", JsonNumber(Workload(KeyframeKind::kPanorama).mean_image_bytes())},
      {"panorama_places_per_lap", Workload::kPlaces},
      {"transport", "gRPC over TCP 127.0.0.1, one connection and one map per stream"},
      {"server",
       "in-process loopmapd assembly (SqliteMapStore, MapRegistry, MapServiceImpl, "
       "ServerBuilder), default MapServiceOptions"},
      {"server_cpu",
       "getrusage(RUSAGE_SELF) of the server process over the timed span; the client runs in a "
       "forked child"},
      {"ack_latency", "client send (before Write) to ack read, every keyframe"},
      {"client_window_0", "client pipelines freely (server max_in_flight_per_stream bounds it)"}};
  const nlohmann::ordered_json ratios = {
      {"ingest_b256_vs_raw_100_per_txn", JsonNumber(b256.keyframes_per_s() / raw_100)},
      {"ingest_b256_vs_raw_1_per_txn", JsonNumber(b256.keyframes_per_s() / raw_1)},
      {"ingest_b1_vs_raw_1_per_txn", JsonNumber(b1.keyframes_per_s() / raw_1)},
      {"raw_100_per_txn_rows_per_s", JsonNumber(raw_100)},
      {"raw_1_per_txn_rows_per_s", JsonNumber(raw_1)}};
  const nlohmann::ordered_json aim = {
      {"descriptor_keyframes_per_server_core_s", kAimKeyframesPerCoreSecond},
      {"best_measured", JsonNumber(best_per_core)},
      {"met", best_per_core >= kAimKeyframesPerCoreSecond}};
  const nlohmann::ordered_json out = {
      {"benchmark", "ingest"},
      {"ok", all_ok},
      {"machine", machine},
      {"config", config},
      {"baselines", baseline_json},
      {"ingest", ingest_json},
      {"stages_without_grpc", stages},
      {"ratios", ratios},
      {"aim", aim},
      {"reference_rows_per_s", {{"raw_100_per_txn", 110000}, {"raw_1_per_txn", 5700}}},
      {"total_seconds",
       JsonNumber(
           std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count())}};
  std::printf("%s\n", DumpJson(out, 2).c_str());
  return all_ok ? 0 : 1;
}

}  // namespace
}  // namespace loopmap::bench

int main(int argc, char** argv) { return loopmap::bench::Main(argc, argv); }
