// SplitIntoSessions: one recorded run cut into sessions, as if several robots
// (or one robot on several days) had driven its parts, each starting its
// odometry at zero with no idea where it is in the others' frame. This is
// how the fleet evaluation makes multi-robot runs from single-robot logs:
// the parts overlap in the world wherever the log revisits a place.
//
// The cuts are at seeded arbitrary keyframes, each session at least
// `min_keyframes` long; a session's odometry is re-expressed relative to its
// own first keyframe (T_first^-1 * T_k), so its first pose is the identity
// and its motions are exactly the log's.
//
// The random numbers come from std::mt19937_64 by modulo (no standard
// distribution, whose output differs between libraries), so a (sessions,
// seed) pair cuts the same log the same way everywhere.
//
// Thread-safety: pure functions.
#ifndef LOOPMAP_CLIENT_DATASETS_FLEET_SPLIT_H_
#define LOOPMAP_CLIENT_DATASETS_FLEET_SPLIT_H_

#include <cstddef>
#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "core/types.h"

namespace loopmap {

struct FleetSplitOptions {
  int sessions = 3;   // Default 3, as the fleet issue's evaluation.
  uint64_t seed = 1;  // Default 1.
  // Fewest keyframes in a session; 0 (default): a quarter of an even share,
  // and at least 2.
  size_t min_keyframes = 0;
};

// One session: keyframes [begin, end) of the run.
struct SessionRange {
  size_t begin = 0;
  size_t end = 0;
};

// The run's `keyframes` cut into options.sessions consecutive sessions that
// cover it. INVALID_ARGUMENT naming the field for sessions < 1 or a run too
// short for that many sessions of min_keyframes.
absl::StatusOr<std::vector<SessionRange>> SplitIntoSessions(size_t keyframes,
                                                            const FleetSplitOptions& options);

// `T_odom_robot[range]` re-expressed from the session's own first keyframe.
std::vector<Pose2> ReZeroedOdometry(const std::vector<Pose2>& T_odom_robot, SessionRange range);

}  // namespace loopmap

#endif  // LOOPMAP_CLIENT_DATASETS_FLEET_SPLIT_H_
