// ReplayInput: what `loopmap replay` streams (keyframes by index) and the
// rows (odometry, ground truth) its summary measures against. One robot's
// run, or with `sessions` a fleet: the run cut into sessions, each streamed
// concurrently as its own robot (`robots`), with seq the keyframe's index in
// the whole run so the rows stay keyed by seq.
#ifndef LOOPMAP_TOOLS_REPLAY_INPUT_H_
#define LOOPMAP_TOOLS_REPLAY_INPUT_H_

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "client/datasets/fleet_split.h"
#include "client/keyframe_log.h"
#include "loopmap/v1/map_service.pb.h"

namespace loopmap {

struct ReplayInput {
  size_t size = 0;
  // Must be safe to call from one thread per session at once.
  std::function<absl::Status(size_t, v1::Keyframe*)> fill;
  std::vector<KeyframeLogRow> rows;
  std::string description;
  size_t most_proposed_loops = 0;      // On one keyframe.
  std::vector<SessionRange> sessions;  // Empty: one robot, in order.
  std::vector<std::string> robots;     // Per session.
};

}  // namespace loopmap

#endif  // LOOPMAP_TOOLS_REPLAY_INPUT_H_
