#include "bench/ingest_run.h"

#include <errno.h>
#include <sys/resource.h>
#include <sys/utsname.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "absl/strings/str_format.h"
#include "absl/strings/strip.h"
#include "base/json_number.h"
#include "bench/ingest_server.h"

namespace loopmap::bench {

Usage ProcessUsage() {
  rusage r{};
  getrusage(RUSAGE_SELF, &r);
  auto seconds = [](const timeval& t) { return t.tv_sec + 1e-6 * t.tv_usec; };
  return {seconds(r.ru_utime), seconds(r.ru_stime), r.ru_nvcsw + r.ru_nivcsw};
}

void Die(const std::string& what) {
  std::fprintf(stderr, "%s: %s\n", program_invocation_short_name, what.c_str());
  std::exit(1);
}

std::string FirstLine(const std::string& path, const std::string& prefix) {
  std::ifstream file(path);
  std::string line;
  while (std::getline(file, line)) {
    absl::string_view rest = line;
    if (absl::ConsumePrefix(&rest, prefix)) return std::string(absl::StripAsciiWhitespace(rest));
  }
  return "";
}

IngestResult RunIngest(IngestClient& client, const IngestRun& run, const std::string& db_path,
                       bool full_sync) {
  ServerConfig config;
  config.db_path = db_path;
  config.max_batch = run.max_batch;
  config.synchronous =
      full_sync ? SqliteOptions::Synchronous::kFull : SqliteOptions::Synchronous::kNormal;
  absl::StatusOr<std::unique_ptr<InProcessServer>> server = InProcessServer::Start(config);
  if (!server.ok()) Die(server.status().ToString());

  StreamPlan plan;
  plan.port = (*server)->port();
  plan.kind = run.kind;
  plan.keyframes = run.keyframes;
  plan.streams = run.streams;
  plan.window = run.window;
  plan.one_map = run.one_map;
  plan.one_after_another = run.one_after_another;
  plan.map_prefix = absl::StrFormat("b%d-s%d-w%d%s%s", run.max_batch, run.streams, run.window,
                                    run.one_map ? "-one" : "", run.one_after_another ? "-seq" : "");
  if (absl::Status status = client.Prepare(plan); !status.ok()) Die(status.ToString());

  IngestResult result;
  result.run = run;
  const Usage before = ProcessUsage();
  absl::StatusOr<ClientReport> report = client.Go();
  const Usage after = ProcessUsage();
  if (!report.ok()) Die(report.status().ToString());
  result.server_rss_mb = std::atof(FirstLine("/proc/self/status", "VmRSS:").c_str()) / 1024.0;
  result.client = *report;
  result.server = {after.user_s - before.user_s, after.system_s - before.system_s,
                   after.context_switches - before.context_switches};
  (*server)->Stop();
  std::error_code error;
  result.db_bytes = static_cast<int64_t>(std::filesystem::file_size(db_path, error));
  std::filesystem::remove(db_path, error);
  std::fprintf(stderr,
               "  %s max_batch=%d streams=%d window=%d: %lld/%d acked, %.0f keyframes/s, "
               "p50 %.2f ms, p99 %.2f ms, %.1f us server CPU/keyframe%s\n",
               KindName(run.kind), run.max_batch, run.streams, run.window,
               static_cast<long long>(result.client.acked), run.keyframes, result.keyframes_per_s(),
               result.client.latency_p50_ms, result.client.latency_p99_ms,
               1e6 * result.server_cpu_s() / result.client.acked,
               result.client.ok ? "" : (" ERROR " + result.client.error).c_str());
  return result;
}

nlohmann::ordered_json ToJson(const IngestResult& r) {
  const ClientReport& c = r.client;
  const double acked = static_cast<double>(std::max<int64_t>(1, c.acked));
  return {{"kind", KindName(r.run.kind)},
          {"max_batch", r.run.max_batch},
          {"streams", r.run.streams},
          {"client_window", r.run.window},
          {"keyframes", r.run.keyframes},
          {"one_map", r.run.one_map},
          {"one_after_another", r.run.one_after_another},
          {"ok", c.ok},
          {"error", c.error},
          {"sent", c.sent},
          {"acked", c.acked},
          {"wall_s", JsonNumber(c.wall_s)},
          {"keyframes_per_s", JsonNumber(r.keyframes_per_s())},
          {"ack_latency_ms",
           {{"mean", JsonNumber(c.latency_mean_ms)},
            {"p50", JsonNumber(c.latency_p50_ms)},
            {"p99", JsonNumber(c.latency_p99_ms)},
            {"max", JsonNumber(c.latency_max_ms)}}},
          {"server_cpu_s",
           {{"user", JsonNumber(r.server.user_s)},
            {"system", JsonNumber(r.server.system_s)},
            {"total", JsonNumber(r.server_cpu_s())}}},
          {"server_cpu_us_per_keyframe", JsonNumber(1e6 * r.server_cpu_s() / acked)},
          {"keyframes_per_server_core_s", JsonNumber(r.keyframes_per_core_s())},
          {"server_cores_busy", JsonNumber(r.server_cpu_s() / c.wall_s)},
          {"server_context_switches_per_keyframe",
           JsonNumber(static_cast<double>(r.server.context_switches) / acked)},
          {"client_cpu_s", JsonNumber(c.client_cpu_s)},
          {"loop_outcomes",
           {{"none", c.outcome_none},
            {"candidates_rejected", c.outcome_rejected},
            {"closure_accepted", c.outcome_accepted}}},
          {"db_bytes_per_keyframe", JsonNumber(static_cast<double>(r.db_bytes) / acked)},
          {"server_rss_mb", JsonNumber(r.server_rss_mb)}};
}

nlohmann::ordered_json MachineJson(const std::string& load_start) {
  utsname host{};
  uname(&host);
  return {{"nproc", sysconf(_SC_NPROCESSORS_ONLN)},
          {"cpu", FirstLine("/proc/cpuinfo", "model name\t: ")},
          {"kernel", std::string(host.release)},
          {"loadavg_start", load_start},
          {"loadavg_end", FirstLine("/proc/loadavg")}};
}

}  // namespace loopmap::bench
