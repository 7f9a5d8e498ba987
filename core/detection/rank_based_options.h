// Options of the rank-based loop-closure framework (Lui & Jarvis §5.1).
#ifndef LOOPMAP_CORE_DETECTION_RANK_BASED_OPTIONS_H_
#define LOOPMAP_CORE_DETECTION_RANK_BASED_OPTIONS_H_

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "core/map_edit.h"
#include "core/verification/panorama_registration.h"

namespace loopmap {

struct RankBasedOptions {
  // S: how many of the best-ranked nodes are considered. The paper gives no
  // value; 5 keeps verification (the expensive step) bounded per keyframe.
  int top_s = 5;
  // T_S: a candidate's Haar score must be below this (lower is better). The
  // paper's -200 is unreachable with the published weights and m = 60 (best
  // possible about -60.8, ALGORITHMS.md §1.6). Calibrated on the simulated
  // "loop" world, panoramas rolled to a canonical heading: true revisits
  // mostly score below the best wrong place, and -15 closes more loops than
  // -20 with none false (the correspondence check and T_D reject what
  // retrieval lets through). Check a change with `loopmap sim --world loop
  // --seed N` (tests/integration/sim_test.cc runs seed 1) and
  // tests/eval/sim_eval_test.cc; on the RTAB-Map images loopmap_image_eval's
  // haar_retrieval decisions carry the scores (decision score = -HaarScore).
  double max_appearance_score = -15.0;
  // Nodes of the same robot within this much travelled distance of the query
  // are already linked by odometry and trivially similar: excluded.
  double recent_exclusion_m = 8.0;
  // The variance gate: a candidate farther from the robot's estimate than
  // max(gate_min_radius_m, gate_variance_scale * variance) is dropped. The
  // paper compares the distance against the variance directly (scale 1); the
  // floor keeps a robot that has barely moved from rejecting everything.
  double gate_variance_scale = 1.0;
  double gate_min_radius_m = 1.0;
  // Correspondence threshold: candidates with fewer geometric inliers are
  // rejected. The paper's SURF threshold is 20 (20-35 is "uncertain").
  int min_inliers = 20;
  // T_D: the selected (closest) candidate is accepted only if its distance to
  // the robot's estimate is below this. Paper: 1 m.
  double max_selection_distance_m = 1.0;
  // 1-sigma position uncertainty of a position-only closure: the robot is
  // somewhere near the matched node, not on it. What the constraint honestly
  // knows when the panoramas carry no depth (or their registration fails).
  double closure_position_sigma_m = 0.5;
  // Default true. When both panoramas carry per-column depth, the closure's
  // translation comes from RANSAC + Umeyama on the verified matches
  // (panorama_registration.h) with the registration's covariance; a
  // registration that fails, or whose yaw disagrees with the column shift by
  // more than the verifier's heading tolerance, falls back to position-only.
  bool metric_from_depth = true;
  // Default 100 (ValidationOptions' uncertain_below_inliers): a closure with
  // fewer verified inliers stays position-only. Such closures are held for
  // validation, and a look-alike's metric pose, with its centimetre sigma,
  // pulls the map into agreement with it before the validation judges it:
  // on aliased-near (tests/eval/sim_eval_test.cc, 20 seeds) metric poses for
  // every closure left false closures, all below this many inliers, in the
  // final maps. Even the metric pose with the position-only sigma left more:
  // a look-alike registers exactly as the twin place, which the validation
  // then finds consistent.
  int metric_min_inliers = 100;
  PanoramaRegistrationOptions registration;
  // Heading 1-sigma used when the image is not panoramic (no column shift).
  double non_panoramic_heading_sigma_rad = 0.5;

  absl::Status Validate() const;
  // Recorded with every audited candidate.
  std::vector<AuditThreshold> Thresholds() const;
};

}  // namespace loopmap

#endif  // LOOPMAP_CORE_DETECTION_RANK_BASED_OPTIONS_H_
