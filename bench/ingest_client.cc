#include "bench/ingest_client.h"

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstring>
#include <map>
#include <mutex>
#include <thread>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "client/map_client.h"
#include "grpcpp/grpcpp.h"

namespace loopmap::bench {
namespace {

using Clock = std::chrono::steady_clock;

double CpuSeconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  auto seconds = [](const timeval& t) { return t.tv_sec + 1e-6 * t.tv_usec; };
  return seconds(usage.ru_utime) + seconds(usage.ru_stime);
}

absl::Status WriteLine(int fd, const std::string& line) {
  const std::string data = line + "\n";
  for (size_t done = 0; done < data.size();) {
    const ssize_t n = write(fd, data.data() + done, data.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return absl::UnavailableError(absl::StrFormat("pipe write: %s", strerror(errno)));
    done += static_cast<size_t>(n);
  }
  return absl::OkStatus();
}

// Byte at a time: lines are short and few, and nothing is left buffered.
absl::StatusOr<std::string> ReadLine(int fd) {
  std::string line;
  for (;;) {
    char c = 0;
    const ssize_t n = read(fd, &c, 1);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return absl::UnavailableError(absl::StrFormat("pipe read: %s", strerror(errno)));
    if (n == 0) return absl::UnavailableError("pipe closed");
    if (c == '\n') return line;
    line.push_back(c);
  }
}

// ---- The child's side. ----

struct StreamRun {
  std::unique_ptr<MapClient> client;
  std::string map;
  std::string robot;
  int keyframes = 0;
  std::vector<Clock::time_point> sent_at;
  std::vector<double> latencies_ms;
  int64_t outcomes[3] = {0, 0, 0};  // None, rejected, accepted.
  StreamSummary summary;
};

std::string FormatPlan(const StreamPlan& plan) {
  return absl::StrFormat("run %d %s %d %d %d %d %d %s", plan.port, KindName(plan.kind),
                         plan.keyframes, plan.streams, plan.window, plan.one_map,
                         plan.one_after_another, plan.map_prefix);
}

absl::StatusOr<StreamPlan> ParsePlan(const std::string& line) {
  std::vector<std::string> words = absl::StrSplit(line, ' ');
  StreamPlan plan;
  int one_map = 0, one_after_another = 0;
  if (words.size() != 9 || words[0] != "run" || !absl::SimpleAtoi(words[1], &plan.port) ||
      !ParseKind(words[2], &plan.kind) || !absl::SimpleAtoi(words[3], &plan.keyframes) ||
      !absl::SimpleAtoi(words[4], &plan.streams) || !absl::SimpleAtoi(words[5], &plan.window) ||
      !absl::SimpleAtoi(words[6], &one_map) || !absl::SimpleAtoi(words[7], &one_after_another) ||
      plan.streams < 1) {
    return absl::InvalidArgumentError("bad plan: " + line);
  }
  plan.one_map = one_map != 0;
  plan.one_after_another = one_after_another != 0;
  plan.map_prefix = words[8];
  return plan;
}

void Stream(const Workload& workload, int window, StreamRun& run) {
  std::mutex mu;
  std::condition_variable acked_cv;
  int64_t acked = 0;
  int64_t next_seq = 0;
  run.sent_at.resize(static_cast<size_t>(run.keyframes));
  run.latencies_ms.reserve(static_cast<size_t>(run.keyframes));
  run.summary = run.client->StreamKeyframes(
      [&](v1::Keyframe* keyframe) {
        if (next_seq >= run.keyframes) return false;
        if (window > 0) {
          std::unique_lock<std::mutex> lock(mu);
          acked_cv.wait(lock, [&] { return next_seq - acked < window; });
        }
        workload.Fill(run.map, next_seq, keyframe, run.robot);
        run.sent_at[static_cast<size_t>(next_seq)] = Clock::now();
        ++next_seq;
        return true;
      },
      [&](const v1::KeyframeResult& result) {
        const Clock::time_point now = Clock::now();
        const auto seq = static_cast<size_t>(result.acked_seq());
        if (seq < run.sent_at.size()) {
          run.latencies_ms.push_back(
              std::chrono::duration<double, std::milli>(now - run.sent_at[seq]).count());
        }
        switch (result.loop_outcome()) {
          case v1::LOOP_OUTCOME_CANDIDATES_REJECTED:
            ++run.outcomes[1];
            break;
          case v1::LOOP_OUTCOME_CLOSURE_ACCEPTED:
            ++run.outcomes[2];
            break;
          default:
            ++run.outcomes[0];
        }
        if (window > 0) {
          std::lock_guard<std::mutex> lock(mu);
          ++acked;
          acked_cv.notify_one();
        }
      });
}

absl::Status Connect(const StreamPlan& plan, std::vector<StreamRun>& runs) {
  runs.clear();
  runs.resize(static_cast<size_t>(plan.streams));
  for (int s = 0; s < plan.streams; ++s) {
    StreamRun& run = runs[static_cast<size_t>(s)];
    grpc::ChannelArguments args;
    args.SetMaxReceiveMessageSize(64 << 20);
    args.SetMaxSendMessageSize(64 << 20);
    // A connection per stream, as separate robots would have.
    args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
    std::shared_ptr<grpc::Channel> channel = grpc::CreateCustomChannel(
        absl::StrFormat("127.0.0.1:%d", plan.port), grpc::InsecureChannelCredentials(), args);
    if (!channel->WaitForConnected(std::chrono::system_clock::now() + std::chrono::seconds(10))) {
      return absl::UnavailableError(absl::StrFormat("cannot connect to port %d", plan.port));
    }
    run.client = std::make_unique<MapClient>(channel);
    run.map = plan.one_map ? plan.map_prefix : absl::StrFormat("%s-%d", plan.map_prefix, s);
    run.robot = absl::StrFormat("r%d", s);
    run.keyframes = plan.keyframes / plan.streams + (s < plan.keyframes % plan.streams ? 1 : 0);
    if (plan.one_map && s > 0) continue;  // Made by the first stream.
    absl::StatusOr<v1::MapInfo> created = run.client->CreateMap(run.map);
    if (!created.ok()) return created.status();
  }
  return absl::OkStatus();
}

ClientReport Summarise(std::vector<StreamRun>& runs, double wall_s, double cpu_s) {
  ClientReport report;
  report.ok = true;
  report.wall_s = wall_s;
  report.client_cpu_s = cpu_s;
  std::vector<double> latencies;
  for (StreamRun& run : runs) {
    report.sent += run.summary.sent;
    report.acked += run.summary.acked;
    report.outcome_none += run.outcomes[0];
    report.outcome_rejected += run.outcomes[1];
    report.outcome_accepted += run.outcomes[2];
    latencies.insert(latencies.end(), run.latencies_ms.begin(), run.latencies_ms.end());
    if (report.ok && !run.summary.status.ok()) {
      report.ok = false;
      report.error = absl::StrFormat("map %s: %s", run.map, run.summary.status.ToString());
    } else if (report.ok && run.summary.acked != run.keyframes) {
      report.ok = false;
      report.error =
          absl::StrFormat("map %s: %d of %d acked", run.map, run.summary.acked, run.keyframes);
    }
  }
  if (latencies.empty()) return report;
  std::sort(latencies.begin(), latencies.end());
  auto at = [&](double q) {
    return latencies[std::min(latencies.size() - 1, static_cast<size_t>(q * latencies.size()))];
  };
  double total = 0.0;
  for (double l : latencies) total += l;
  report.latency_mean_ms = total / static_cast<double>(latencies.size());
  report.latency_p50_ms = at(0.50);
  report.latency_p99_ms = at(0.99);
  report.latency_max_ms = latencies.back();
  return report;
}

std::string FormatReport(const ClientReport& r) {
  return absl::StrFormat("done %d %d %d %.9g %.9g %.9g %.9g %.9g %.9g %d %d %d|%s", r.ok, r.sent,
                         r.acked, r.wall_s, r.client_cpu_s, r.latency_mean_ms, r.latency_p50_ms,
                         r.latency_p99_ms, r.latency_max_ms, r.outcome_none, r.outcome_rejected,
                         r.outcome_accepted, r.error);
}

absl::StatusOr<ClientReport> ParseReport(const std::string& line) {
  const size_t bar = line.find('|');
  std::vector<std::string> words = absl::StrSplit(line.substr(0, bar), ' ');
  ClientReport r;
  int ok = 0;
  if (bar == std::string::npos || words.size() != 13 || words[0] != "done" ||
      !absl::SimpleAtoi(words[1], &ok) || !absl::SimpleAtoi(words[2], &r.sent) ||
      !absl::SimpleAtoi(words[3], &r.acked) || !absl::SimpleAtod(words[4], &r.wall_s) ||
      !absl::SimpleAtod(words[5], &r.client_cpu_s) ||
      !absl::SimpleAtod(words[6], &r.latency_mean_ms) ||
      !absl::SimpleAtod(words[7], &r.latency_p50_ms) ||
      !absl::SimpleAtod(words[8], &r.latency_p99_ms) ||
      !absl::SimpleAtod(words[9], &r.latency_max_ms) ||
      !absl::SimpleAtoi(words[10], &r.outcome_none) ||
      !absl::SimpleAtoi(words[11], &r.outcome_rejected) ||
      !absl::SimpleAtoi(words[12], &r.outcome_accepted)) {
    return absl::InternalError("bad client report: " + line);
  }
  r.ok = ok != 0;
  r.error = line.substr(bar + 1);
  return r;
}

// One plan per iteration: connect, "ready", wait for "go", stream, "done".
[[noreturn]] void ChildMain(int in, int out) {
  std::map<KeyframeKind, std::unique_ptr<Workload>> workloads;
  for (;;) {
    absl::StatusOr<std::string> line = ReadLine(in);
    if (!line.ok()) _exit(0);  // The parent is done (or gone).
    absl::StatusOr<StreamPlan> plan = ParsePlan(*line);
    std::vector<StreamRun> runs;
    absl::Status ready = plan.status();
    if (ready.ok()) {
      auto& workload = workloads[plan->kind];
      if (workload == nullptr) workload = std::make_unique<Workload>(plan->kind);
      ready = Connect(*plan, runs);
    }
    if (!ready.ok()) {
      (void)WriteLine(out, "error " + ready.ToString());
      continue;
    }
    if (!WriteLine(out, "ready").ok()) _exit(1);
    absl::StatusOr<std::string> go = ReadLine(in);
    if (!go.ok() || *go != "go") _exit(1);

    const double cpu_start = CpuSeconds();
    const Clock::time_point start = Clock::now();
    std::vector<std::thread> threads;
    const Workload& workload = *workloads[plan->kind];
    for (StreamRun& run : runs) {
      threads.emplace_back([&workload, &plan, &run] { Stream(workload, plan->window, run); });
      if (plan->one_after_another) threads.back().join();
    }
    for (std::thread& thread : threads) {
      if (thread.joinable()) thread.join();
    }
    const double wall_s = std::chrono::duration<double>(Clock::now() - start).count();
    const ClientReport report = Summarise(runs, wall_s, CpuSeconds() - cpu_start);
    runs.clear();  // Channels close before the parent stops its server.
    if (!WriteLine(out, FormatReport(report)).ok()) _exit(1);
  }
}

}  // namespace

absl::StatusOr<std::unique_ptr<IngestClient>> IngestClient::Fork() {
  int down[2];  // Parent -> child.
  int up[2];    // Child -> parent.
  if (pipe(down) != 0 || pipe(up) != 0) {
    return absl::InternalError(absl::StrFormat("pipe: %s", strerror(errno)));
  }
  const pid_t pid = fork();
  if (pid < 0) return absl::InternalError(absl::StrFormat("fork: %s", strerror(errno)));
  if (pid == 0) {
    close(down[1]);
    close(up[0]);
    ChildMain(down[0], up[1]);
  }
  close(down[0]);
  close(up[1]);
  return std::unique_ptr<IngestClient>(new IngestClient(pid, down[1], up[0]));
}

IngestClient::~IngestClient() {
  close(to_child_);  // The child exits on end of input.
  close(from_child_);
  int status = 0;
  waitpid(pid_, &status, 0);
}

absl::Status IngestClient::Send(const std::string& line) { return WriteLine(to_child_, line); }

absl::StatusOr<std::string> IngestClient::Receive() { return ReadLine(from_child_); }

absl::Status IngestClient::Prepare(const StreamPlan& plan) {
  if (absl::Status sent = Send(FormatPlan(plan)); !sent.ok()) return sent;
  absl::StatusOr<std::string> answer = Receive();
  if (!answer.ok()) return answer.status();
  if (*answer != "ready") return absl::UnavailableError("client: " + *answer);
  return absl::OkStatus();
}

absl::StatusOr<ClientReport> IngestClient::Go() {
  if (absl::Status sent = Send("go"); !sent.ok()) return sent;
  absl::StatusOr<std::string> answer = Receive();
  if (!answer.ok()) return answer.status();
  return ParseReport(*answer);
}

}  // namespace loopmap::bench
