// The laser counterpart of the rank-based framework: for a keyframe with a
// 2-D scan, retrieve the nearest places by Scan Context (ring-key kd-tree,
// then the full rotation-searched distance), drop candidates outside the
// robot's variance gate, verify the best few by point-to-line ICP seeded with
// the descriptor's yaw (and the prediction), check each fit against the
// estimate and for free-space consistency, and accept the verified candidate
// with the largest overlap. Unlike the image path the closure carries the full relative pose
// and the registration's covariance.
//
// Thresholds were tuned on the CARMEN logs intel, aces and freiburg-079
// streamed through loopmapd (loopmap replay --format carmen; zero false
// closures at these values, numbers at ServerIcpOptions). Thread-safety: a pure function.
#ifndef LOOPMAP_CORE_DETECTION_LASER_DETECTOR_H_
#define LOOPMAP_CORE_DETECTION_LASER_DETECTOR_H_

#include <optional>
#include <string>
#include <vector>

#include "absl/functional/function_ref.h"
#include "absl/status/status.h"
#include "core/appearance/laser/scan_context_index.h"
#include "core/detection/rank_based_detector.h"
#include "core/verification/laser/icp2d.h"

namespace loopmap {

struct LaserDetectorOptions {
  ScanContextOptions descriptor;  // 20 rings x 60 sectors, 20 m.
  Icp2dOptions icp = ServerIcpOptions();
  int top_k = 20;              // Candidates retrieved.
  int verify_candidates = 10;  // ... of which this many are registered.
  // Candidates farther in Scan Context distance are not registered.
  double max_descriptor_distance = 0.35;
  // Variance gate: a retrieved candidate farther from the query's estimate
  // than max(gate_min_radius_m, scale * (query variance + candidate
  // variance)) is not registered. The candidate's variance counts too (the
  // image path uses the query's alone): each is a radius from the map's
  // anchor, and with scan-registered odometry edges (scan_odometry.h) a
  // node's variance grows by the fused sigmas while the chain still drifts
  // in heading. Through loopmapd (make eval's carmen table, 21 runs: as
  // given, drift 0.02 and 0.05, seeds 1-3), query variance only at 1.0 ->
  // 1.5 -> the pair at 1.5: aces at drift 0.05 came back from a 170 m loop
  // 11-13 m off against a 10.6 m gate (1.0), and from 120 m loops whose
  // closures had cut the query's variance to 2.5 m, 7-8 m off against 3.8 m
  // (1.5); with the pair its map RMSE is 0.84 / 0.47 / 0.50 m (was 0.97 /
  // 0.67 / 2.76 at 1.0) and no run accepts a false closure. With the
  // odometry alone (--scan-odometry off) the query's gate at 1.5 let one
  // through on aces (drift 0.05, seed 2), as it had let 2 and 5 through
  // before the free-space check below. More candidates pass, so more are
  // registered and a replay takes longer (the time column of
  // tests/carmen_eval_test.cc's table; bench/laser_keyframe_bench's
  // baseline gates on the query's variance).
  double gate_variance_scale = 1.5;
  // False: the query's variance alone, as the image path gates (and this
  // detector did before; bench/laser_keyframe_bench's baseline).
  bool gate_on_both_variances = true;
  double gate_min_radius_m = 2.0;
  // The registered relative pose must agree with the map's prediction
  // (PoseConsistency): chi2(3) at 0.99, prediction sigmas as for proposals.
  // Without this, a corridor registered from its other end (heading off by
  // pi) was accepted on freiburg-079 and folded the map (RMSE 0.05 -> 23 m).
  double max_mahalanobis_sq = 11.34;
  double min_position_sigma_m = 0.2;
  double heading_sigma_per_metre = 0.1;
  double min_heading_sigma_rad = 0.05;
  // Candidates near the map's estimate, beside the retrieved ones: up to
  // spatial_candidates eligible nodes within the variance gate, nearest
  // first, at least spatial_min_spacing nodes apart in id (one per earlier
  // pass), registered from the predicted relative pose. Scan Context misses
  // a revisit seen from a shifted position; the estimate does not.
  int spatial_candidates = 3;
  int spatial_min_spacing = 10;
  // Spatial candidates lie at most this far from the estimate (and inside
  // the gate).
  double spatial_max_distance_m = 1.0;
  // A registration that puts the two scans farther apart than this is not a
  // revisit of the same place (the ground-truth rule calls > 2 m false), even
  // when the fit is right: PLICP registers scans 2-3 m apart in a room.
  double max_registered_distance_m = 1.5;
  // Seeds per candidate, tried in order until one registration is accepted
  // and consistent: the Scan Context yaw with zero translation, the predicted
  // relative pose, then the yaw one sector either side. At most
  // max_registrations ICP calls per keyframe.
  bool seed_from_prediction = true;
  bool seed_neighbour_sectors = true;
  int max_registrations = 16;
  // Query scans with more returns than this are decimated (every k-th
  // return) before registration: 360-beam scans cost twice as much for the
  // same fit. 0 keeps every return.
  int max_query_points = 200;
  // Free-space consistency of an accepted registration (AgreementAlongBeams,
  // both ways): reject when more than this fraction of one scan's visible
  // points lie where the other scan's beams passed beyond them (by more than
  // free_space_tolerance_m). It is what allows the looser ICP acceptance of
  // ServerIcpOptions. Measured through loopmapd on registrations that passed
  // every other check: correct fits of true revisits have a violation p95 of
  // 0.04 on intel and freiburg-079 but 0.17 on aces (p90 0.13); wrong fits
  // landing > 2 m from the truth had 0.15-0.38 (freiburg-079 510 -> 0:
  // 0.153, overlap 0.62). At 0.15 aces closes 33 true revisits, at 0.12 30,
  // at 0.10 26 (no false closure at any); 0.12 keeps a margin below the
  // wrong fits.
  double max_free_space_violation = 0.12;
  double free_space_tolerance_m = 0.3;

  absl::Status Validate() const;
  // Recorded with every audited candidate.
  std::vector<AuditThreshold> Thresholds() const;

  // ICP acceptance for the server: looser than the offline evaluation's
  // (overlap 0.8), because the server also gates each registration against
  // the robot's estimate and by free-space consistency, which remove the
  // false fits a loose overlap lets in: loosening overlap and condition
  // together with the free-space check closed more true revisits on all
  // three CARMEN logs with still no false closure. Measure a change through
  // loopmapd (`loopmap replay --format carmen`, or tests/carmen_eval_test.cc,
  // whose table counts closures, false ones and revisit recall per run).
  // Widening the variance gate instead was measured when edges carried the
  // odometry alone (before scan-registered edges): scale 1.5 then let 2 false
  // closures through on aces and 5 on freiburg-079, past the gate the
  // estimate no longer protecting a fit of a look-alike room. With
  // scan-registered edges and the free-space check, 1.5 is the default
  // (gate_variance_scale; tests/carmen_eval_test.cc).
  // Covariance floor 0.08 m / 0.02 rad (was 0.01 m / 0.002 rad): accepted
  // registrations are off against the corrected poses by more than the old
  // floor claimed (loopmap_laser_eval reports their translation and
  // rotation errors), so with it correct closures on aces failed the
  // backend's loop chi2 quarantine and the rest bent the map; the carmen
  // table's map RMSE (tests/carmen_eval_test.cc) shows the floor's effect.
  static Icp2dOptions ServerIcpOptions() {
    Icp2dOptions options;
    options.min_overlap = 0.45;
    options.min_information_condition = 0.05;
    options.min_sigma_xy_m = 0.08;
    options.min_sigma_theta_rad = 0.02;
    return options;
  }
};

struct LaserQuery {
  NodeId id;
  Pose2 T_world_estimate;
  double variance = 0.0;
  const ScanContext* descriptor = nullptr;
  const LaserPoints* points = nullptr;
};

struct LaserMapView {
  const ScanContextIndex& index;
  const PoseGraph& graph;
  absl::FunctionRef<const LaserPoints*(NodeId)> points;
  absl::FunctionRef<bool(NodeId)> eligible;
};

Detection DetectLaser(const LaserQuery& query, const LaserMapView& map,
                      const LaserDetectorOptions& options);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_DETECTION_LASER_DETECTOR_H_
