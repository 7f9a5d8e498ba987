// PoseConsistency: does a measured relative pose agree with what the map
// predicts? The squared Mahalanobis distance of the SE(2) innovation
// Between(T_measured, T_predicted), under the measurement's covariance plus
// an isotropic prediction uncertainty (position sigma_p, heading sigma_theta).
// Used for robot-proposed loops and for verified laser closures, so that a
// registration that fits (a corridor seen from the other end, say) but
// contradicts the robot's own estimate is not accepted.
#ifndef LOOPMAP_CORE_DETECTION_POSE_CONSISTENCY_H_
#define LOOPMAP_CORE_DETECTION_POSE_CONSISTENCY_H_

#include <array>

#include "core/types.h"

namespace loopmap {

struct PoseInnovation {
  Pose2 error;                 // Between(T_measured, T_predicted), angle wrapped.
  double mahalanobis_sq = 0.0;
};

PoseInnovation PoseInnovationOf(const Pose2& T_predicted, const Pose2& T_measured,
                                const std::array<double, 9>& measured_covariance,
                                double sigma_p, double sigma_theta);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_DETECTION_POSE_CONSISTENCY_H_
