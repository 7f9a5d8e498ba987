// RunIngest: one ingest configuration end to end, shared by ingest_bench and
// fleet_ingest_bench: a fresh in-process loopmapd on a fresh SQLite file,
// the forked client's plan streamed into it, the server's CPU over the timed
// span (getrusage of this process: the client is another one) and its
// resident memory at the end, then the server stopped and the file removed.
// ToJson gives the run's JSON object; Die ends a benchmark on a setup error.
#ifndef LOOPMAP_BENCH_INGEST_RUN_H_
#define LOOPMAP_BENCH_INGEST_RUN_H_

#include <cstdint>
#include <string>

#include "bench/ingest_client.h"
#include "bench/ingest_workload.h"
#include "nlohmann/json.hpp"

namespace loopmap::bench {

struct Usage {
  double user_s = 0.0;
  double system_s = 0.0;
  int64_t context_switches = 0;
};
Usage ProcessUsage();

struct IngestRun {
  KeyframeKind kind = KeyframeKind::kDescriptor;
  int max_batch = 256;
  int streams = 1;
  int window = 0;
  int keyframes = 0;               // In total, over the streams.
  bool one_map = false;            // StreamPlan::one_map.
  bool one_after_another = false;  // StreamPlan::one_after_another.
};

struct IngestResult {
  IngestRun run;
  ClientReport client;
  Usage server;  // Over the timed span.
  int64_t db_bytes = 0;
  double server_rss_mb = 0.0;  // This process's VmRSS after the run, server still up.
  double keyframes_per_s() const { return client.acked / client.wall_s; }
  double server_cpu_s() const { return server.user_s + server.system_s; }
  double keyframes_per_core_s() const { return client.acked / server_cpu_s(); }
};

[[noreturn]] void Die(const std::string& what);
// The first line of `path` that starts with `prefix`, without it ("" if none).
std::string FirstLine(const std::string& path, const std::string& prefix = "");

IngestResult RunIngest(IngestClient& client, const IngestRun& run, const std::string& db_path,
                       bool full_sync);
// The machine a run measured: cores, CPU model, kernel, load average at
// `load_start` (read before the runs) and now.
nlohmann::ordered_json MachineJson(const std::string& load_start);

// Rates over a zero time (a run that acked nothing, a clock too coarse) are
// null (JsonNumber).
nlohmann::ordered_json ToJson(const IngestResult& r);

}  // namespace loopmap::bench

#endif  // LOOPMAP_BENCH_INGEST_RUN_H_
