// Steer: which of its free frontier headings the simulated robot drives
// next, obeying the server's navigation target.
//
// Priority (issue 5, paper §5.1-5.2):
//   1. a validation goal (the neighbour of a pending closure to revisit): the
//      free heading closest to the bearing from the robot's current estimate
//      to the goal, and its distance (the robot drives no further); skipped
//      when the robot is already within arrival_radius_m of it, where the
//      bearing means nothing;
//   2. a recommended world heading (one of the headings the robot sent): the
//      free heading closest to it, read in the frame the headings were sent
//      in (the estimate at sending time), so a correction of the estimate in
//      the same ack does not turn "the heading I offered" into another one;
//   3. otherwise the free heading with the least change (closest to ahead).
// No free heading: turn around (pi) without driving.
//
// Thread-safety: pure functions.
#ifndef LOOPMAP_CLIENT_SIM_STEERING_H_
#define LOOPMAP_CLIENT_SIM_STEERING_H_

#include <optional>
#include <vector>

#include "client/sim/world.h"
#include "core/types.h"

namespace loopmap::sim {

struct SteeringCommand {
  // The robot's estimate when it sent the headings: the frame of heading_world.
  Pose2 T_world_estimate_sent;
  // The robot's estimate now (the server's corrected pose from the ack).
  Pose2 T_world_estimate;
  std::optional<Point2> validation_goal;  // World frame.
  std::optional<double> heading_world;    // World frame, radians.
  double arrival_radius_m = 0.5;
};

enum class SteeringReason { kValidationGoal, kRecommendedHeading, kLeastChange, kTurnAround };
const char* SteeringReasonName(SteeringReason reason);

struct SteeringDecision {
  double relative_heading = 0.0;  // Robot frame: the turn before driving.
  bool drive = true;              // False when turning around in place.
  SteeringReason reason = SteeringReason::kLeastChange;
  // With kValidationGoal: how far the goal is from the estimate, so the robot
  // can stop at it instead of driving past (a validating match is looked for
  // within 1.25 n node spacings of the pending closure's matched node).
  std::optional<double> goal_distance_m;
};

// `free_relative`: the free headings in the robot frame (FreeFrontierHeadings).
SteeringDecision Steer(const std::vector<double>& free_relative, const SteeringCommand& command);

// The element of `free_relative` closest in angle to `relative`; requires a
// non-empty list. Ties go to the earlier element.
double ClosestHeading(const std::vector<double>& free_relative, double relative);

}  // namespace loopmap::sim

#endif  // LOOPMAP_CLIENT_SIM_STEERING_H_
