// `loopmap replay --map NAME DIR`: streams a keyframe log into the server like
// a robot would, with progress, and a summary that always names the last
// acked sequence number, even when the server dies mid-stream.
#include <cstdio>

#include "absl/strings/str_format.h"
#include "base/status_macros.h"
#include "client/keyframe_log_source.h"
#include "tools/commands.h"
#include "tools/json_convert.h"
#include "tools/trajectory_error.h"

namespace loopmap {

absl::Status RunReplay(MapClient& client, const CliArgs& args) {
  LM_ASSIGN_OR_RETURN(std::string map, args.required("map"));
  if (args.positional().size() != 1) {
    return absl::InvalidArgumentError("usage: replay --map NAME DIR");
  }
  const std::string dir = args.positional()[0];
  const std::string robot = args.get("robot").value_or("robot-1");
  LM_ASSIGN_OR_RETURN(KeyframeLogSource source,
                      KeyframeLogSource::Open(dir, map, robot, !args.has("no-panoramic")));
  const size_t total = source.size();
  std::fprintf(stderr, "replaying %zu keyframes from %s into map \"%s\"\n", total, dir.c_str(),
               map.c_str());

  size_t next = 0;
  absl::Status read_error;
  int64_t closures = 0;
  size_t acked = 0;
  const size_t progress_every = std::max<size_t>(1, total / 20);
  StreamSummary summary = client.StreamKeyframes(
      [&](v1::Keyframe* keyframe) {
        if (next >= total) return false;
        read_error = source.Fill(next++, keyframe);
        return read_error.ok();
      },
      [&](const v1::KeyframeResult& ack) {
        if (ack.loop_outcome() == v1::LOOP_OUTCOME_CLOSURE_ACCEPTED ||
            ack.loop_outcome() == v1::LOOP_OUTCOME_CLOSURE_PENDING) {
          ++closures;
          std::fprintf(stderr, "  seq %lld: closure %lld node %lld ~ node %lld (%d inliers)\n",
                       static_cast<long long>(ack.acked_seq()),
                       static_cast<long long>(ack.closure().closure_id()),
                       static_cast<long long>(ack.node_id()),
                       static_cast<long long>(ack.closure().matched_node()),
                       ack.closure().inliers());
        }
        if (++acked % progress_every == 0 || acked == total) {
          std::fprintf(stderr, "  %3zu%%  acked seq %lld\n", 100 * acked / total,
                       static_cast<long long>(ack.acked_seq()));
        }
      });
  std::printf("sent %lld, acked %lld, last acked seq %lld, closures %lld\n",
              static_cast<long long>(summary.sent), static_cast<long long>(summary.acked),
              static_cast<long long>(summary.last_acked_seq), static_cast<long long>(closures));
  std::fflush(stdout);
  LM_RETURN_IF_ERROR(read_error);
  LM_RETURN_IF_ERROR(summary.status);
  if (summary.acked != static_cast<int64_t>(total)) {
    return absl::DataLossError(absl::StrFormat("only %d of %d keyframes were acked",
                                               summary.acked, total));
  }
  absl::StatusOr<FullGraph> graph = client.GetGraph(map);
  if (graph.ok()) {
    const TrajectoryError error = ComputeTrajectoryError(source.rows(), *graph);
    if (error.compared > 0) {
      std::printf("trajectory error over %d nodes: odometry RMSE %.3f m (max %.3f), "
                  "map RMSE %.3f m (max %.3f)\n",
                  error.compared, error.odometry_rmse_m, error.odometry_max_m, error.map_rmse_m,
                  error.map_max_m);
    }
  }
  return absl::OkStatus();
}

}  // namespace loopmap
