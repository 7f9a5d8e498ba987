// RegisterPanoramaPair: the metric relative pose of two 360-degree panoramas
// that carry per-column depth (Keyframe.depth: the horizontal range along
// each column's ray), from the inlier correspondences of VerifyPanoramaPair.
//
// The column shift alone gives only the heading change, so until now a
// panorama closure claimed the robot stood ON the matched node (a revisit
// 1.4 m off was a 1.4 m error in the constraint). With depth, each inlier
// match becomes a pair of points in the two body frames,
//     p = d(u) * (cos bearing(u), sin bearing(u), 0)     (core/panorama.h)
// and RANSAC + Umeyama (rigid/rigid_registration.h, paper §4.5) fits
// T_candidate_query with the registration's own covariance.
//
// The points are planar (z = 0): a column's depth says nothing about the
// height of a feature on it. A keypoint on a depth edge (neighbouring columns
// more than `max_depth_step_m` apart) or without a return is skipped: which
// surface it lies on is ambiguous.
//
// Pure and thread-safe.
#ifndef LOOPMAP_CORE_VERIFICATION_PANORAMA_REGISTRATION_H_
#define LOOPMAP_CORE_VERIFICATION_PANORAMA_REGISTRATION_H_

#include <optional>
#include <string>
#include <vector>

#include "Eigen/Core"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/verification/descriptor_matcher.h"
#include "core/verification/image_features.h"
#include "core/verification/rigid/rigid_registration.h"

namespace loopmap {

struct PanoramaRegistrationOptions {
  // RANSAC + Umeyama settings. Default inlier threshold 0.25 m: one column of
  // bearing quantisation (2 pi / 320) at 8 m is 0.16 m.
  RigidRegistrationOptions rigid = [] {
    RigidRegistrationOptions o;
    o.inlier_threshold_m = 0.25;
    return o;
  }();
  // Defaults 0.2 m and 25 m: returns outside are not used.
  double min_depth_m = 0.2;
  double max_depth_m = 25.0;
  // Default 0.3 m: a keypoint whose column's depth differs from a neighbour's
  // by more than this lies on a depth edge and is skipped.
  double max_depth_step_m = 0.3;
  // INVALID_ARGUMENT naming the field.
  absl::Status Validate() const;
};

// The body-frame point of keypoint `k` of a panorama with `depth`, or nullopt
// when it has no usable depth (see above).
std::optional<Eigen::Vector3d> PanoramaPoint(const FeaturePoint& keypoint, int image_width,
                                             const std::vector<float>& depth,
                                             const PanoramaRegistrationOptions& options);

// T_candidate_query (planar, with covariance) from `matches` between the
// query's and the candidate's keypoints. INVALID_ARGUMENT when a depth vector
// does not have one value per image column, a match index is out of range,
// or the options are invalid. Too few usable points is a rejected result.
absl::StatusOr<RigidRegistration> RegisterPanoramaPair(
    const ImageFeatures& query, const std::vector<float>& query_depth,
    const ImageFeatures& candidate, const std::vector<float>& candidate_depth,
    const std::vector<FeatureMatch>& matches, const PanoramaRegistrationOptions& options = {});

// Why `registration` cannot stand as the closure's metric pose, or "" when it
// can: it must be accepted, and its yaw must agree with the column shift's
// heading change (VerifyPanoramaPair) within `tolerance_rad`, two independent
// estimates of the same rotation. The server and the benchmark share this rule.
std::string MetricPoseProblem(const RigidRegistration& registration, double heading_change_rad,
                              double tolerance_rad);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_VERIFICATION_PANORAMA_REGISTRATION_H_
