// LoopClosingPlanner: where a robot should go to close a loop (Lui & Jarvis
// §5.1, "active loop closing"), one decision per keyframe.
//
// Modes: the robot starts in pure exploration; once it has travelled D_I
// since its last valid closure it switches to loop closing + exploration and
// is given a target node. Active validation (§5.2) holds while the robot has
// a pending closure (the engine decides when it starts and ends): the target
// is the closure's matched node k and the robot is sent to the most convenient
// pre-commit neighbour of k (least change of heading), one hop further at
// each attempt; the plan it left resumes afterwards.
//
//   D_max = detection radius / drift rate   (1.5 m / 6 % = 25 m)
//   D_I   = ceil(0.25 * D_max)              (7 m)
//   D_F   = distance travelled since the last valid closure at the target or
//           one of its pre-commit (odometry) neighbours; reset only then.
//   Target: L = nodes by variance ascending with Euclidean distances D_E to
//   the robot. If D_E[0] + D_F < D_max, L[0]. Otherwise H = nodes with
//   variance below half the robot's: if D_F < D_max, the lowest-variance node
//   of H with D_F + D_E < D_max, else the nearest node of H.
//   Heading: from the robot's free frontier headings, in pure exploration the
//   least change of heading that does not lead onto an explored node; in loop
//   closing the one closest to the target's bearing, avoiding explored nodes
//   that are not near the target.
//
// Pure: O(nodes) per decision (no sorting: only L[0] and the best member of
// H are needed). Thread-safe.
#ifndef LOOPMAP_CORE_PLANNING_LOOP_CLOSING_PLANNER_H_
#define LOOPMAP_CORE_PLANNING_LOOP_CLOSING_PLANNER_H_

#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "base/strong_id.h"
#include "core/graph/pose_graph.h"
#include "core/planning/planner_state.h"

namespace loopmap {

const char* PlannerModeName(PlannerMode mode);

struct PlannerOptions {
  // Positional drift of the robot's odometry, as a fraction of distance
  // (the paper measured 5.64 % and planned with 6 %).
  double drift_rate = 0.06;
  // How far from a node a revisit is still recognised (paper: about 1.5 m).
  double detection_radius_m = 1.5;
  // Keyframe spacing; a frontier heading is probed this far ahead.
  double node_spacing_m = 1.0;
  // A probe point closer than this to an existing node is "explored".
  double explored_radius_m = 0.6;
  // In loop-closing mode an explored heading costs this much extra turn: a
  // new route to the target is preferred when it is within this much of the
  // target's bearing, else the known way back is taken. (In pure exploration
  // an explored heading is taken only when nothing else is free.)
  double explored_heading_penalty_rad = 1.0;
  // The target is re-chosen after this much travel (or at once after a
  // closure or a mode change), not at every keyframe: choosing is O(nodes),
  // and a target a couple of metres old is as good a goal. Measured: choosing
  // at every keyframe halved the server's keyframes per core on a 20k-node map.
  double retarget_every_m = 2.0;

  double max_travel_m() const { return detection_radius_m / drift_rate; }  // D_max
  double loop_closing_after_m() const;                                     // D_I
  absl::Status Validate() const;
};

struct PlannerInput {
  const PoseGraph& graph;  // Including the robot's new node.
  NodeId robot_node;       // The node just created for the robot.
  double step_m = 0.0;     // Distance travelled since its previous node.
  // The node the keyframe was validly closed against, if it was.
  std::optional<NodeId> closed_with;
  std::vector<double> frontier_headings;  // World frame, radians; may be empty.
  // False for a keyframe replayed after a restoration that is not the
  // robot's latest: its modes and distances still advance, but no target or
  // heading is chosen (O(nodes) each) for a robot that has long moved on.
  bool decide = true;
};

struct PlannerDecision {
  PlannerState state;  // To carry into the next decision.
  std::optional<NodeId> target;
  Pose2 target_pose;
  std::optional<double> heading;  // Recommended world heading, if any was offered.
  Pose2 visit_pose;               // Of state.validation->visit, when set.
  std::string reason;
};

PlannerDecision PlanNextStep(const PlannerState& previous, const PlannerInput& input,
                             const PlannerOptions& options);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_PLANNING_LOOP_CLOSING_PLANNER_H_
