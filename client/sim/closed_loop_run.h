// RunClosedLoop: the closed-loop simulated robot of issue 5 -- a SimRobot in
// a World that, at every step, reads its free frontier headings at its true
// pose, stops for a keyframe (panorama PNG, per-column depth, raw odometry,
// the headings in the world frame of its ESTIMATE), waits for the server's
// ack, adopts the ack's pose as its estimate and obeys the ack's navigation
// target (Steer()), then turns and drives about one metre (less when that
// would pass the validation goal).
//
// The robot only knows its estimate: frontier headings go out as estimated
// heading + relative angle, and a validation goal's bearing is taken from the
// estimate. Odometry stays raw (the server derives motion from it); only the
// navigation estimate is corrected, by the ack's pose, between acks by dead
// reckoning from odometry.
//
// Deterministic in (options, world) given a deterministic server.
// Thread-safety: reentrant; distinct calls share nothing.
#ifndef LOOPMAP_CLIENT_SIM_CLOSED_LOOP_RUN_H_
#define LOOPMAP_CLIENT_SIM_CLOSED_LOOP_RUN_H_

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "client/sim/frontier_headings.h"
#include "client/sim/lockstep_stream.h"
#include "client/sim/renderer.h"
#include "client/sim/sim_robot.h"
#include "client/sim/steering.h"
#include "client/sim/world.h"
#include "loopmap/v1/map_service.pb.h"

namespace loopmap::sim {

struct ClosedLoopOptions {
  std::string map;  // Required.
  std::string robot_id = "sim-1";
  uint64_t seed = 1;    // Odometry noise.
  int steps = 150;      // Keyframes sent; the run's hard cap.
  double move_m = 1.0;  // Drive per step (the keyframe spacing).
  // Towards a validation goal the robot drives only as far as the goal (its
  // estimate of it), but at least this much, so it stops where the server
  // looks for the validating match instead of up to move_m past it.
  double min_validation_move_m = 0.3;
  double seconds_per_step = 2.0;  // Keyframe stamps: seq * this.
  SimRobotOptions robot;
  FrontierOptions frontier;
  RenderOptions render;

  absl::Status Validate() const;
};

// One keyframe of the run and what the server answered.
struct ClosedLoopStep {
  int64_t seq = 0;
  double distance_m = 0.0;            // True distance driven before this keyframe.
  Pose2 T_world_robot;                // Ground truth.
  Pose2 T_odom_robot;                 // Raw odometry, as sent.
  Pose2 T_world_estimate_sent;        // The robot's estimate when it sent it.
  Pose2 T_world_estimate;             // The ack's pose, adopted.
  std::vector<double> free_relative;  // Free headings, robot frame.
  v1::KeyframeResult ack;
  SteeringDecision steering;  // What the robot did next (unset on the last step).
};

struct ClosedLoopRecord {
  std::vector<ClosedLoopStep> steps;
  int revocations = 0;  // Acks that carried a revocation (map restorations).
};

// Called after each ack with the step just recorded.
using ClosedLoopProgressFn = std::function<void(const ClosedLoopStep&)>;

// Runs options.steps keyframes through `exchange`. Fails when the exchange
// fails (the record so far is lost with it: a run is all or nothing).
absl::StatusOr<ClosedLoopRecord> RunClosedLoop(const ClosedLoopOptions& options, const World& world,
                                               KeyframeExchange& exchange,
                                               const ClosedLoopProgressFn& progress = nullptr);

// The steering command an ack gives a robot that sent its headings from
// T_world_estimate_sent (exposed for tests).
SteeringCommand CommandFromAck(const v1::KeyframeResult& ack, const Pose2& T_world_estimate_sent);

}  // namespace loopmap::sim

#endif  // LOOPMAP_CLIENT_SIM_CLOSED_LOOP_RUN_H_
