// TucRun: the TUC SLAM dataset (Neubert, Schubert & Protzel 2019) as a robot
// would stream it to loopmapd: velocity odometry integrated into keyframes,
// and every scored appearance loop candidate ("loop t1 t2 score") attached to
// the keyframe at the later of its two times, naming the keyframe nearest the
// earlier one by stamp. Candidates carry no relative pose: the robot only
// claims "I am where I was then", which the proposal states as identity with
// a position sigma and an unknown heading.
//
// Format (readme.upstream.txt): `odom2 t vx vy omega var_vx var_vy var_omega`
// (10 Hz, robot frame), `loop t1 t2 score`; ground truth `point2 t x y ...`
// and `angle t yaw ...` (5 Hz).
#ifndef LOOPMAP_CLIENT_TUC_TUC_RUN_H_
#define LOOPMAP_CLIENT_TUC_TUC_RUN_H_

#include <filesystem>
#include <optional>
#include <vector>

#include "absl/status/statusor.h"
#include "core/types.h"

namespace loopmap {

struct TucOptions {
  // A keyframe every this much odometry motion (or time, for a robot that
  // stands still while candidates arrive).
  double keyframe_spacing_m = 0.5;
  double keyframe_rotation_rad = 0.35;
  double keyframe_max_interval_s = 5.0;
  // Candidates below this score are not sent.
  double min_score = 0.0;
  // Position 1-sigma of an appearance-only candidate, metres; heading sigma
  // is pi (a corridor can be revisited in either direction).
  double candidate_position_sigma_m = 1.0;
};

struct TucCandidate {
  double matched_stamp = 0.0;  // A keyframe stamp, exactly.
  double earlier_time = 0.0;   // The candidate's own times, for evaluation.
  double later_time = 0.0;
  double score = 0.0;
};

struct TucKeyframe {
  int64_t seq = 0;
  double stamp = 0.0;
  Pose2 T_odom_robot;
  std::optional<Pose2> ground_truth;
  std::vector<TucCandidate> candidates;
};

struct TucRun {
  std::vector<TucKeyframe> keyframes;
  int candidates_read = 0;
  int candidates_sent = 0;
};

// `ground_truth` may be empty. Errors name the file and line.
absl::StatusOr<TucRun> ReadTucRun(const std::filesystem::path& input,
                                  const std::filesystem::path& ground_truth,
                                  const TucOptions& options);

// Ground-truth position at time t, linearly interpolated; nullopt outside.
struct TucGroundTruth {
  std::vector<double> t;
  std::vector<Pose2> pose;
  std::optional<Pose2> At(double time) const;
};
absl::StatusOr<TucGroundTruth> ReadTucGroundTruth(const std::filesystem::path& path);

}  // namespace loopmap

#endif  // LOOPMAP_CLIENT_TUC_TUC_RUN_H_
