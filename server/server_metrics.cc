#include "server/server_metrics.h"

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/map_edit.h"

namespace loopmap {

std::string EscapeLabelValue(const std::string& value) {
  std::string escaped;
  for (char c : value) {
    if (c == '\\') {
      escaped += "\\\\";
    } else if (c == '"') {
      escaped += "\\\"";
    } else if (c == '\n') {
      escaped += "\\n";
    } else {
      escaped += c;
    }
  }
  return escaped;
}

void ServerMetrics::ObserveAck(const std::string& map, double latency_s) {
  std::lock_guard<std::mutex> lock(mu_);
  AckStats& stats = acks_[map];
  ++stats.count;
  stats.sum_s += latency_s;
  for (size_t i = 0; i < kAckLatencyBuckets.size(); ++i) {
    if (latency_s <= kAckLatencyBuckets[i]) {
      ++stats.buckets[i];
      break;
    }
  }
}

void ServerMetrics::ObserveRefusedKeyframe(const std::string& map) {
  std::lock_guard<std::mutex> lock(mu_);
  ++acks_[map].refused;
}

void ServerMetrics::ObserveHttpRequest(int status) {
  std::lock_guard<std::mutex> lock(mu_);
  ++http_[status];
}

namespace {

void Header(std::string& out, const char* name, const char* type, const char* help) {
  absl::StrAppend(&out, "# HELP ", name, " ", help, "\n# TYPE ", name, " ", type, "\n");
}

std::string MapLabel(const std::string& map) {
  return absl::StrCat("map=\"", EscapeLabelValue(map), "\"");
}

}  // namespace

std::string ServerMetrics::Render(const std::vector<MapGauges>& maps, int64_t database_bytes,
                                  const std::optional<std::string>& only_map) const {
  std::lock_guard<std::mutex> lock(mu_);
  std::map<std::string, AckStats> acks;
  for (const auto& [map, stats] : acks_) {
    if (!only_map.has_value() || map == *only_map) acks[map] = stats;
  }
  std::string out;
  Header(out, "loopmap_acks_total", "counter", "Keyframes acked (durable) since start.");
  for (const auto& [map, stats] : acks) {
    absl::StrAppend(&out, "loopmap_acks_total{", MapLabel(map), "} ", stats.count, "\n");
  }
  Header(out, "loopmap_keyframes_refused_total", "counter",
         "Keyframes answered with an error since start.");
  for (const auto& [map, stats] : acks) {
    absl::StrAppend(&out, "loopmap_keyframes_refused_total{", MapLabel(map), "} ", stats.refused,
                    "\n");
  }
  Header(out, "loopmap_ack_latency_seconds", "histogram",
         "From a keyframe's arrival to its durable ack.");
  for (const auto& [map, stats] : acks) {
    int64_t cumulative = 0;
    for (size_t i = 0; i < kAckLatencyBuckets.size(); ++i) {
      cumulative += stats.buckets[i];
      absl::StrAppend(&out, "loopmap_ack_latency_seconds_bucket{", MapLabel(map), ",le=\"",
                      absl::StrFormat("%g", kAckLatencyBuckets[i]), "\"} ", cumulative, "\n");
    }
    absl::StrAppend(&out, "loopmap_ack_latency_seconds_bucket{", MapLabel(map), ",le=\"+Inf\"} ",
                    stats.count, "\n");
    absl::StrAppend(&out, "loopmap_ack_latency_seconds_sum{", MapLabel(map), "} ",
                    absl::StrFormat("%.9g", stats.sum_s), "\n");
    absl::StrAppend(&out, "loopmap_ack_latency_seconds_count{", MapLabel(map), "} ", stats.count,
                    "\n");
  }
  Header(out, "loopmap_nodes", "gauge", "Nodes in the map's head version.");
  for (const MapGauges& gauges : maps) {
    absl::StrAppend(&out, "loopmap_nodes{", MapLabel(gauges.map), "} ", gauges.summary.node_count,
                    "\n");
  }
  Header(out, "loopmap_head_version", "gauge", "The map's head version.");
  for (const MapGauges& gauges : maps) {
    absl::StrAppend(&out, "loopmap_head_version{", MapLabel(gauges.map), "} ",
                    gauges.summary.head_version, "\n");
  }
  Header(out, "loopmap_closures", "gauge", "Closures by state.");
  for (const MapGauges& gauges : maps) {
    for (ClosureState state :
         {ClosureState::kCandidate, ClosureState::kRejected, ClosureState::kPending,
          ClosureState::kAccepted, ClosureState::kRevoked}) {
      absl::StrAppend(&out, "loopmap_closures{", MapLabel(gauges.map), ",state=\"",
                      ClosureStateName(state), "\"} ",
                      gauges.summary.closures_by_state[static_cast<int>(state)], "\n");
    }
  }
  Header(out, "loopmap_commits_total", "counter",
         "Store transactions of the map since its session opened.");
  for (const MapGauges& gauges : maps) {
    absl::StrAppend(&out, "loopmap_commits_total{", MapLabel(gauges.map), "} ",
                    gauges.summary.commits, "\n");
  }
  Header(out, "loopmap_restorations", "gauge",
         "Restorations (a closure revoked, later inputs replayed) in the map's history.");
  for (const MapGauges& gauges : maps) {
    absl::StrAppend(&out, "loopmap_restorations{", MapLabel(gauges.map), "} ", gauges.restorations,
                    "\n");
  }
  Header(out, "loopmap_http_requests_total", "counter", "HTTP requests answered, by status.");
  for (const auto& [status, count] : http_) {
    absl::StrAppend(&out, "loopmap_http_requests_total{code=\"", status, "\"} ", count, "\n");
  }
  Header(out, "loopmap_database_bytes", "gauge", "The SQLite database file plus its WAL.");
  absl::StrAppend(&out, "loopmap_database_bytes ", database_bytes, "\n");
  return out;
}

}  // namespace loopmap
