// JudgeSimRun: a closed-loop simulated run (`loopmap sim`) and the server's
// final map, judged against the ground truth only the simulator knows --
// which closures are false, how far the robot drove between valid closures,
// and how far the map and raw odometry are from the truth.
//
// Definitions (issue 5):
//   * a closure is false when the TRUE positions of its two nodes are more
//     than false_closure_m apart; "left" means accepted or pending at the end;
//   * stretches are the true distances driven between the query keyframes of
//     the closures accepted at the end: from the start to the first, between
//     consecutive ones, and from the last to the end of the run; the share
//     under D_max (paper §5.1: 1.5 m / 6 % = 25 m) is what active loop closing
//     is for;
//   * trajectory errors come from ComputeTrajectoryError (map frame = the
//     first keyframe's, which is the world frame for every named world).
// Only nodes of the run's robot are judged; closures touching other nodes are
// skipped.
//
// Thread-safety: a pure function.
#ifndef LOOPMAP_TOOLS_SIM_REPORT_H_
#define LOOPMAP_TOOLS_SIM_REPORT_H_

#include <string>
#include <vector>

#include "client/map_client.h"
#include "client/sim/closed_loop_run.h"
#include "core/types.h"
#include "tools/trajectory_error.h"

namespace loopmap {

struct SimReportOptions {
  double false_closure_m = 2.0;
  double max_travel_m = 25.0;  // D_max.
};

struct JudgedClosure {
  v1::Closure closure;
  Pose2 T_world_query;  // Ground truth of the two nodes.
  Pose2 T_world_matched;
  double true_distance_m = 0.0;
  bool false_closure = false;
};

struct SimRunReport {
  std::vector<JudgedClosure> closures;
  int accepted = 0, pending = 0, revoked = 0;
  int false_proposed = 0;  // In any state: what the server was fooled into considering.
  int false_left = 0;      // Accepted or pending at the end.
  int false_revoked = 0;   // Caught.
  int true_revoked = 0;    // Valid closures that were revoked anyway.
  std::vector<double> stretches_m;
  double max_stretch_m = 0.0;
  double stretches_under_max_travel = 0.0;  // Fraction in [0, 1].
  // The furthest the robot got from its start, in truth: how much of the
  // world the run explored (aliasing only shows once it reaches a repeat).
  double max_reach_m = 0.0;
  int restorations = 0;          // Acks carrying a revocation.
  int validation_keyframes = 0;  // Acked in ACTIVE_VALIDATION mode.
  TrajectoryError error;
};

SimRunReport JudgeSimRun(const sim::ClosedLoopRecord& record, const FullGraph& graph,
                         const std::vector<v1::Closure>& closures, const std::string& robot_id,
                         const SimReportOptions& options = {});

// The stretches between closure points `closed_at_m` (distances along the
// run, any order) over a run of total_m: start to first, ..., last to end.
std::vector<double> StretchesBetween(std::vector<double> closed_at_m, double total_m);

}  // namespace loopmap

#endif  // LOOPMAP_TOOLS_SIM_REPORT_H_
