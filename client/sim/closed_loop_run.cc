#include "client/sim/closed_loop_run.h"

#include <algorithm>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "base/status_macros.h"
#include "opencv2/imgcodecs.hpp"

namespace loopmap::sim {
namespace {

Pose2 FromProto(const v1::Pose2D& p) { return {p.x(), p.y(), p.theta()}; }

absl::StatusOr<std::string> EncodePng(const cv::Mat& image) {
  std::vector<uchar> bytes;
  try {
    if (!cv::imencode(".png", image, bytes)) return absl::InternalError("cv::imencode failed");
  } catch (const cv::Exception& e) {
    return absl::InternalError(absl::StrCat("cv::imencode: ", e.what()));
  }
  return std::string(bytes.begin(), bytes.end());
}

absl::StatusOr<v1::Keyframe> MakeKeyframe(const ClosedLoopOptions& options, const World& world,
                                          const ClosedLoopStep& step) {
  v1::Keyframe keyframe;
  keyframe.set_map(options.map);
  keyframe.set_robot_id(options.robot_id);
  keyframe.set_seq(step.seq);
  keyframe.set_stamp(static_cast<double>(step.seq) * options.seconds_per_step);
  keyframe.mutable_odometry()->set_x(step.T_odom_robot.x);
  keyframe.mutable_odometry()->set_y(step.T_odom_robot.y);
  keyframe.mutable_odometry()->set_theta(step.T_odom_robot.theta);
  const Panorama panorama = RenderPanorama(world, step.T_world_robot, options.render);
  LM_ASSIGN_OR_RETURN(*keyframe.mutable_image(), EncodePng(panorama.image));
  keyframe.set_panoramic(true);
  keyframe.mutable_depth()->Assign(panorama.depth.begin(), panorama.depth.end());
  for (double relative : step.free_relative) {
    keyframe.add_frontier_headings(WrapAngle(step.T_world_estimate_sent.theta + relative));
  }
  return keyframe;
}

}  // namespace

absl::Status ClosedLoopOptions::Validate() const {
  if (map.empty()) return absl::InvalidArgumentError("ClosedLoopOptions.map is required");
  if (robot_id.empty()) return absl::InvalidArgumentError("ClosedLoopOptions.robot_id is empty");
  if (steps < 1 || steps > 100000) {
    return absl::InvalidArgumentError(
        absl::StrCat("ClosedLoopOptions.steps ", steps, " must be in [1, 100000]"));
  }
  LM_RETURN_IF_ERROR(frontier.Validate());
  if (!(move_m > 0.0 && move_m < frontier.clear_m)) {
    return absl::InvalidArgumentError(
        absl::StrCat("ClosedLoopOptions.move_m ", move_m,
                     " must be in (0, frontier.clear_m = ", frontier.clear_m, ")"));
  }
  if (!(min_validation_move_m > 0.0 && min_validation_move_m <= move_m)) {
    return absl::InvalidArgumentError(absl::StrCat("ClosedLoopOptions.min_validation_move_m ",
                                                   min_validation_move_m,
                                                   " must be in (0, move_m = ", move_m, "]"));
  }
  if (!(seconds_per_step > 0.0)) {
    return absl::InvalidArgumentError("ClosedLoopOptions.seconds_per_step must be positive");
  }
  if (!(robot.step_m > 0.0) || !(robot.turn_step_rad > 0.0)) {
    return absl::InvalidArgumentError("SimRobotOptions step sizes must be positive");
  }
  LM_RETURN_IF_ERROR(OdometryNoiseOptions::ForDriftFraction(robot.drift_fraction).Validate());
  return render.Validate();
}

SteeringCommand CommandFromAck(const v1::KeyframeResult& ack, const Pose2& T_world_estimate_sent) {
  SteeringCommand command;
  command.T_world_estimate_sent = T_world_estimate_sent;
  command.T_world_estimate = ack.has_pose() ? FromProto(ack.pose()) : T_world_estimate_sent;
  const v1::NavigationTarget& nav = ack.navigation();
  if (nav.has_validation_node()) {
    command.validation_goal = Point2{nav.validation_pose().x(), nav.validation_pose().y()};
  }
  if (nav.has_heading()) command.heading_world = nav.heading();
  return command;
}

absl::StatusOr<ClosedLoopRecord> RunClosedLoop(const ClosedLoopOptions& options, const World& world,
                                               KeyframeExchange& exchange,
                                               const ClosedLoopProgressFn& progress) {
  LM_RETURN_IF_ERROR(options.Validate());
  // Every named world starts at the origin facing +x, so world, odometry and
  // map frames coincide at the first keyframe.
  SimRobot robot(options.robot, options.seed);
  ClosedLoopRecord record;
  Pose2 T_world_estimate;  // Dead reckoning between acks.
  Pose2 T_odom_at_ack;
  for (int k = 0; k < options.steps; ++k) {
    ClosedLoopStep step;
    step.seq = k;
    step.distance_m = robot.distance_m();
    step.T_world_robot = robot.T_world_robot();
    step.T_odom_robot = robot.T_odom_robot();
    step.T_world_estimate_sent =
        Compose(T_world_estimate, Between(T_odom_at_ack, robot.T_odom_robot()));
    step.free_relative = FreeFrontierHeadings(world, step.T_world_robot, options.frontier);
    LM_ASSIGN_OR_RETURN(const v1::Keyframe keyframe, MakeKeyframe(options, world, step));
    LM_ASSIGN_OR_RETURN(step.ack, exchange.Exchange(keyframe));
    if (step.ack.acked_seq() != step.seq) {
      return absl::InternalError(absl::StrCat("sent keyframe seq ", step.seq,
                                              ", got the ack of seq ", step.ack.acked_seq()));
    }
    if (step.ack.has_revocation()) ++record.revocations;
    const SteeringCommand command = CommandFromAck(step.ack, step.T_world_estimate_sent);
    step.T_world_estimate = command.T_world_estimate;
    T_world_estimate = step.T_world_estimate;
    T_odom_at_ack = robot.T_odom_robot();
    if (k + 1 < options.steps) {
      step.steering = Steer(step.free_relative, command);
      double drive_m = step.steering.drive ? options.move_m : 0.0;
      if (step.steering.goal_distance_m) {
        drive_m = std::clamp(*step.steering.goal_distance_m, options.min_validation_move_m,
                             options.move_m);
      }
      robot.Move(step.steering.relative_heading, drive_m);
    }
    record.steps.push_back(std::move(step));
    if (progress) progress(record.steps.back());
  }
  return record;
}

}  // namespace loopmap::sim
