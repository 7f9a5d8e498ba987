#include "client/sim/steering.h"

#include <cmath>
#include <numbers>

namespace loopmap::sim {

const char* SteeringReasonName(SteeringReason reason) {
  switch (reason) {
    case SteeringReason::kValidationGoal:
      return "validation_goal";
    case SteeringReason::kRecommendedHeading:
      return "recommended_heading";
    case SteeringReason::kLeastChange:
      return "least_change";
    case SteeringReason::kTurnAround:
      return "turn_around";
  }
  return "unknown";
}

double ClosestHeading(const std::vector<double>& free_relative, double relative) {
  double best = free_relative.front();
  double best_gap = std::abs(WrapAngle(best - relative));
  for (double h : free_relative) {
    const double gap = std::abs(WrapAngle(h - relative));
    if (gap < best_gap - 1e-12) best = h, best_gap = gap;
  }
  return best;
}

SteeringDecision Steer(const std::vector<double>& free_relative, const SteeringCommand& command) {
  if (free_relative.empty())
    return {std::numbers::pi, false, SteeringReason::kTurnAround, std::nullopt};
  const Pose2& now = command.T_world_estimate;
  if (command.validation_goal) {
    const double dx = command.validation_goal->x - now.x, dy = command.validation_goal->y - now.y;
    if (std::hypot(dx, dy) > command.arrival_radius_m) {
      const double bearing = WrapAngle(std::atan2(dy, dx) - now.theta);
      return {ClosestHeading(free_relative, bearing), true, SteeringReason::kValidationGoal,
              std::hypot(dx, dy)};
    }
  }
  if (command.heading_world) {
    const double relative = WrapAngle(*command.heading_world - command.T_world_estimate_sent.theta);
    return {ClosestHeading(free_relative, relative), true, SteeringReason::kRecommendedHeading,
            std::nullopt};
  }
  return {ClosestHeading(free_relative, 0.0), true, SteeringReason::kLeastChange, std::nullopt};
}

}  // namespace loopmap::sim
