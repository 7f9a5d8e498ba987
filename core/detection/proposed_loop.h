// ProposedLoop: a loop candidate a robot found itself and sent with a
// keyframe; decided by GateProposedLoops (proposed_loop_gate.h).
#ifndef LOOPMAP_CORE_DETECTION_PROPOSED_LOOP_H_
#define LOOPMAP_CORE_DETECTION_PROPOSED_LOOP_H_

#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include "core/types.h"

namespace loopmap {

// A loop candidate proposed by the robot (see ProposedLoopGate).
struct ProposedLoop {
  std::optional<int64_t> matched_node;  // Exactly one of these two is set.
  std::optional<double> matched_stamp;
  Pose2 T_matched_query;
  std::array<double, 9> covariance{};  // Row-major over (x, y, theta).
  double score = 0.0;
  std::string source;
};

}  // namespace loopmap

#endif  // LOOPMAP_CORE_DETECTION_PROPOSED_LOOP_H_
