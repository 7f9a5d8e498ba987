// PlannerState: what one robot's loop-closing planner carries from one
// keyframe to the next (its mode, D_F, its target, a pending closure being
// validated). Plain values: the planner (loop_closing_planner.h) steps them,
// the store keeps the state after each input (JournalEntry::planner) so a
// restart or a restoration resumes exactly where the robot was.
#ifndef LOOPMAP_CORE_PLANNING_PLANNER_STATE_H_
#define LOOPMAP_CORE_PLANNING_PLANNER_STATE_H_

#include <cstddef>
#include <optional>
#include <vector>

#include "base/strong_id.h"
#include "core/types.h"

namespace loopmap {

enum class PlannerMode { kPureExploration = 1, kLoopClosing = 2, kActiveValidation = 3 };

// A pending closure being validated (paper §5.2), carried with the robot.
struct PendingValidation {
  ClosureId closure;
  NodeId matched;               // k, the node the closure matched.
  VersionId restore_to;         // The restoration point: the version before it.
  size_t pre_commit_edges = 0;  // Edges of the graph at the restoration point.
  int attempt = 0;              // Keyframes taken since the closure.
  std::optional<NodeId> visit;  // Where the robot was last sent.
  // rings[h - 1]: the nodes h hops from k over the pre-commit edges. Those
  // edges never change, so the rings are found once (O(edges)) and each
  // later keyframe only picks among them; empty until first needed.
  std::vector<std::vector<NodeId>> rings;
  int max_attempts = 3;  // How many rings will be needed.
  // T_pre * T_post^-1 for the robot's node at the commit: carries a pose the
  // closure corrected back to where odometry alone put it, so a validating
  // match can be weighed against the closure's absence (active_validation).
  Pose2 undo_correction;
};

struct PlannerState {
  PlannerMode mode = PlannerMode::kPureExploration;
  double distance_since_closure_m = 0.0;  // D_F
  std::optional<NodeId> target;
  double since_target_chosen_m = 0.0;
  std::optional<PendingValidation> validation;
};

}  // namespace loopmap

#endif  // LOOPMAP_CORE_PLANNING_PLANNER_STATE_H_
