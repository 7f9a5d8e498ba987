#include "tools/fleet_stream.h"

#include <algorithm>
#include <cstdio>
#include <mutex>
#include <numeric>
#include <thread>

#include "absl/strings/str_format.h"
#include "tools/trajectory_error.h"

namespace loopmap {

absl::Status StreamSessions(MapClient& client, ReplayInput& source, bool quiet) {
  const size_t total = source.size;
  std::fprintf(stderr, "replaying %zu keyframes from %s as %zu concurrent sessions:", total,
               source.description.c_str(), source.sessions.size());
  for (size_t s = 0; s < source.sessions.size(); ++s) {
    std::fprintf(stderr, " %s [%zu, %zu)", source.robots[s].c_str(), source.sessions[s].begin,
                 source.sessions[s].end);
  }
  std::fprintf(stderr, "\n");
  std::mutex mu;  // Progress lines and the counters below.
  size_t acked_total = 0;
  const size_t progress_every = std::max<size_t>(1, total / 20);
  std::vector<StreamSummary> summaries(source.sessions.size());
  std::vector<absl::Status> read_errors(source.sessions.size());
  std::vector<std::thread> streams;
  for (size_t s = 0; s < source.sessions.size(); ++s) {
    streams.emplace_back([&, s] {
      size_t next = source.sessions[s].begin;
      const size_t end = source.sessions[s].end;
      summaries[s] = client.StreamKeyframes(
          [&](v1::Keyframe* keyframe) {
            if (next >= end) return false;
            read_errors[s] = source.fill(next++, keyframe);
            return read_errors[s].ok();
          },
          [&](const v1::KeyframeResult& ack) {
            std::lock_guard<std::mutex> lock(mu);
            if (!quiet && (ack.loop_outcome() == v1::LOOP_OUTCOME_CLOSURE_ACCEPTED ||
                           ack.loop_outcome() == v1::LOOP_OUTCOME_CLOSURE_PENDING)) {
              std::fprintf(stderr, "  %s seq %lld: closure %lld node %lld ~ node %lld\n",
                           source.robots[s].c_str(), static_cast<long long>(ack.acked_seq()),
                           static_cast<long long>(ack.closure().closure_id()),
                           static_cast<long long>(ack.node_id()),
                           static_cast<long long>(ack.closure().matched_node()));
            }
            if (++acked_total % progress_every == 0 || acked_total == total) {
              std::fprintf(stderr, "  %3zu%%  acked %zu of %zu\n", 100 * acked_total / total,
                           acked_total, total);
            }
          });
    });
  }
  for (std::thread& stream : streams) stream.join();
  absl::Status first_error;
  for (size_t s = 0; s < source.sessions.size(); ++s) {
    const SessionRange& range = source.sessions[s];
    std::printf("session %s: sent %lld, acked %lld, last acked seq %lld\n",
                source.robots[s].c_str(), static_cast<long long>(summaries[s].sent),
                static_cast<long long>(summaries[s].acked),
                static_cast<long long>(summaries[s].last_acked_seq));
    absl::Status status = !read_errors[s].ok() ? read_errors[s] : summaries[s].status;
    if (status.ok() && summaries[s].acked != static_cast<int64_t>(range.end - range.begin)) {
      status = absl::DataLossError(absl::StrFormat("session %s: only %d of %d keyframes acked",
                                                   source.robots[s], summaries[s].acked,
                                                   range.end - range.begin));
    }
    if (first_error.ok()) first_error = status;
  }
  std::fflush(stdout);
  return first_error;
}

FleetFrames CountFrames(const FullGraph& graph) {
  std::vector<size_t> parent(graph.nodes.size());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](size_t i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  };
  for (const v1::GraphEdge& edge : graph.edges) {
    const auto a = static_cast<size_t>(edge.from());
    const auto b = static_cast<size_t>(edge.to());
    if (a >= parent.size() || b >= parent.size()) continue;
    parent[find(a)] = find(b);
  }
  std::vector<int64_t> size(parent.size(), 0);
  for (size_t i = 0; i < parent.size(); ++i) ++size[find(i)];
  FleetFrames out;
  int64_t largest = 0;
  for (size_t i = 0; i < parent.size(); ++i) {
    if (size[i] == 0) continue;
    ++out.frames;
    largest = std::max(largest, size[i]);
  }
  out.nodes_outside_largest = static_cast<int64_t>(parent.size()) - largest;
  return out;
}

void PrintFleetSummary(MapClient& client, const std::string& map,
                       const std::vector<KeyframeLogRow>& rows, const FullGraph& graph) {
  const FleetFrames frames = CountFrames(graph);
  std::printf("frames at the end: %d (%lld nodes outside the largest)\n", frames.frames,
              static_cast<long long>(frames.nodes_outside_largest));
  absl::StatusOr<std::vector<v1::Closure>> closures = client.ListClosures(map);
  if (!closures.ok()) return;
  const ClosureTruth truth(rows, graph);
  int accepted = 0, held = 0, rejected = 0, judged = 0, false_ones = 0;
  for (const v1::Closure& closure : *closures) {
    if (closure.query_robot() == closure.matched_robot()) continue;
    if (closure.state() != v1::CLOSURE_STATE_ACCEPTED) {
      (closure.state() == v1::CLOSURE_STATE_REJECTED ? rejected : held) += 1;
      continue;
    }
    ++accepted;
    const std::optional<double> distance = truth.Distance(closure);
    if (!distance) continue;
    ++judged;
    false_ones += *distance > 2.0;
  }
  std::printf(
      "inter-robot closures: %d accepted (%d judged, %d false: > 2 m apart in truth), %d held or "
      "revoked, %d rejected\n",
      accepted, judged, false_ones, held, rejected);
}

}  // namespace loopmap
