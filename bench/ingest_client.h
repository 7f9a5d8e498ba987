// IngestClient: ingest_bench's robots, in a child process of their own, so the
// parent's getrusage(RUSAGE_SELF) is the server's CPU alone.
//
// The child is forked before the parent starts any thread (gRPC included) and
// has never touched gRPC before the fork. The parent drives it over two pipes,
// one plan at a time: Prepare() has it connect one channel (own TCP
// connection) per stream and create the maps, Go() has it stream and returns
// what it measured.
//
// Thread-safety: the parent-side object is used from one thread.
#ifndef LOOPMAP_BENCH_INGEST_CLIENT_H_
#define LOOPMAP_BENCH_INGEST_CLIENT_H_

#include <sys/types.h>

#include <cstdint>
#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "bench/ingest_workload.h"

namespace loopmap::bench {

struct StreamPlan {
  int port = 0;  // On 127.0.0.1.
  KeyframeKind kind = KeyframeKind::kDescriptor;
  int keyframes = 0;  // In total, split evenly over the streams.
  int streams = 1;    // Each on its own connection, as robot "r<stream>".
  // All streams into one map "<prefix>" (a fleet), else each into its own
  // map "<prefix>-<stream>".
  bool one_map = false;
  // The streams one after another instead of all at once (the fleet's
  // baseline: the same robots, sequentially).
  bool one_after_another = false;
  // Most keyframes a stream has sent but not seen acked; 0 = no limit (the
  // client pipelines freely and the server's per-stream limit applies).
  int window = 0;
  std::string map_prefix;
};

// What the client measured between Go() and the last ack of every stream.
struct ClientReport {
  bool ok = false;
  std::string error;  // First failed stream, if any.
  int64_t sent = 0;
  int64_t acked = 0;
  double wall_s = 0.0;
  double client_cpu_s = 0.0;  // The child's user + system time.
  // Send (just before Write) to ack (Read returned), over every keyframe.
  double latency_mean_ms = 0.0;
  double latency_p50_ms = 0.0;
  double latency_p99_ms = 0.0;
  double latency_max_ms = 0.0;
  int64_t outcome_none = 0;
  int64_t outcome_rejected = 0;
  int64_t outcome_accepted = 0;
};

class IngestClient {
 public:
  // Forks the client process. Call before any thread exists.
  static absl::StatusOr<std::unique_ptr<IngestClient>> Fork();
  ~IngestClient();  // Ends the child and reaps it.

  // The child connects and creates the maps; returns once it is ready to go.
  absl::Status Prepare(const StreamPlan& plan);
  // Streams the prepared plan; returns when every stream has ended.
  absl::StatusOr<ClientReport> Go();

 private:
  IngestClient(pid_t pid, int to_child, int from_child)
      : pid_(pid), to_child_(to_child), from_child_(from_child) {}
  absl::Status Send(const std::string& line);
  absl::StatusOr<std::string> Receive();

  pid_t pid_;
  int to_child_;
  int from_child_;
};

}  // namespace loopmap::bench

#endif  // LOOPMAP_BENCH_INGEST_CLIENT_H_
