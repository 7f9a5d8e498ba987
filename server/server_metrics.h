// ServerMetrics: what loopmapd counts while it runs, and its Prometheus text
// exposition (https://prometheus.io/docs/instrumenting/exposition_formats/).
//
// Counted as they happen: acks and their latency (keyframe read from the
// stream -> its durable ack ready, decoding and feature extraction included)
// per map, keyframes refused per map (bad input, a failed commit; not those
// naming a map the caller may not use or that does not exist, so a client
// cannot grow the series), HTTP requests by status code. Read at scrape time from the sessions:
// nodes, head version, closures by state, commits and restorations per map; from the file system:
// the database's size (main file + WAL). Thread-safety: Observe* and Render are safe from any
// thread.
#ifndef LOOPMAP_SERVER_SERVER_METRICS_H_
#define LOOPMAP_SERVER_SERVER_METRICS_H_

#include <array>
#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "server/map_session.h"

namespace loopmap {

class ServerMetrics {
 public:
  // Upper bounds (seconds) of the ack latency histogram's buckets; +Inf last.
  static constexpr std::array<double, 13> kAckLatencyBuckets = {
      0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 5, 10};

  void ObserveAck(const std::string& map, double latency_s);
  void ObserveRefusedKeyframe(const std::string& map);
  void ObserveHttpRequest(int status);

  struct MapGauges {
    std::string map;
    MapSummary summary;
    int64_t restorations = 0;
  };
  // The whole exposition: the counters above, `maps`' gauges, and the
  // database size. With `only_map` (a scoped token's) the per-map counters
  // of other maps are left out.
  std::string Render(const std::vector<MapGauges>& maps, int64_t database_bytes,
                     const std::optional<std::string>& only_map = std::nullopt) const;

 private:
  struct AckStats {
    int64_t count = 0;
    double sum_s = 0;
    std::array<int64_t, kAckLatencyBuckets.size()> buckets{};  // Not cumulative.
    int64_t refused = 0;
  };

  mutable std::mutex mu_;
  std::map<std::string, AckStats> acks_;  // By map name.
  std::map<int, int64_t> http_;           // By status code.
};

// Prometheus label value escaping: backslash, double quote and newline.
std::string EscapeLabelValue(const std::string& value);

}  // namespace loopmap

#endif  // LOOPMAP_SERVER_SERVER_METRICS_H_
