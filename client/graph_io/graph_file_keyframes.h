// GraphFileKeyframes: a 2-D pose-graph file (g2o or TORO, se2_graph_io.h) as
// the keyframe stream of the one robot that made it, so `loopmap import`
// feeds it to loopmapd like a live robot: node k is keyframe k, its odometry
// the chain of the file's odometry edges (the file's vertices are an
// optimiser's guess, not what the robot measured), and every loop edge a
// robot-proposed loop on the later of its two keyframes, which the server
// gates and decides like its own candidates rather than trusting it.
//
// A loop stated backwards (from the later node to the earlier) is inverted,
// its covariance carried over by the adjoint, so the proposal always reads
// "this keyframe in the matched keyframe's frame".
//
// Errors (INVALID_ARGUMENT, naming the node's file id): a node other than the
// first with no odometry edge from its predecessor (the file is not one
// robot's chain, e.g. a multi-session graph); an information matrix that
// cannot be inverted. Thread-safety: a pure function.
#ifndef LOOPMAP_CLIENT_GRAPH_IO_GRAPH_FILE_KEYFRAMES_H_
#define LOOPMAP_CLIENT_GRAPH_IO_GRAPH_FILE_KEYFRAMES_H_

#include <array>
#include <cstddef>
#include <vector>

#include "absl/status/statusor.h"
#include "client/graph_io/se2_graph_io.h"
#include "core/types.h"

namespace loopmap {

struct GraphFileLoop {
  size_t matched = 0;                  // Index of the earlier keyframe.
  Pose2 T_matched_query;               // This keyframe in the matched keyframe's frame.
  std::array<double, 9> covariance{};  // Row-major over (x, y, theta).
};

struct GraphFileKeyframe {
  Pose2 T_odom_robot;                           // Chained odometry, node 0 at the origin.
  std::array<double, 9> odometry_covariance{};  // Of the step from the previous keyframe.
  std::vector<GraphFileLoop> loops;
};

absl::StatusOr<std::vector<GraphFileKeyframe>> GraphFileKeyframes(const Se2GraphFile& graph);

}  // namespace loopmap

#endif  // LOOPMAP_CLIENT_GRAPH_IO_GRAPH_FILE_KEYFRAMES_H_
