// EvaluateLaserLoops: offline loop-closure evaluation of Scan Context
// retrieval + PLICP verification on one CARMEN log, against its corrected
// poses (ALGORITHMS.md 5; issue 3, "Evaluation").
//
// Protocol (online order, as a robot would run it):
//  - keyframes by KeyframeSelector on the ODOM poses (0.5 m / 0.35 rad);
//  - for query keyframe i, the index holds keyframes 0..i-1 and the caller-side
//    exclusion keeps only j <= i - 1 - exclude_recent (default 50): more than
//    50 keyframes between the two;
//  - ground truth: the pair (i, j) is a TRUE loop if their corrected poses are
//    < true_loop_m (1 m) apart, DEFINITELY FALSE if > false_loop_m (2 m),
//    AMBIGUOUS in between (ignored by the primary precision, counted false by
//    the strict one). Query i "has a loop" if any admissible j is a true loop;
//  - retrieve top_k by ScanContextIndex::Query; verify the best
//    verify_candidates of them (descriptor distance <= max_descriptor_distance)
//    by RegisterScans(reference = candidate, sensor = query) seeded with
//    (0, 0, Scan Context yaw); the detection of query i is the accepted
//    candidate with the highest ICP overlap, its score that overlap.
// Metrics: the PR curve over the score, AP (sum of precision x recall steps),
// recall at 100 % precision, Recall@1/@5 of retrieval, verification success
// (accepted / attempted among true-loop candidates) and false acceptance
// (among definitely-false ones), relative-transform error of accepted
// detections against Between(gt_candidate, gt_query), per-keyframe
// detection + verification time (descriptor, query, ICP; p50 / p99).
//
// Pure apart from reading the clock; thread-compatible.
#ifndef LOOPMAP_CLIENT_DATASETS_LASER_LOOP_EVAL_H_
#define LOOPMAP_CLIENT_DATASETS_LASER_LOOP_EVAL_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "client/datasets/carmen_reader.h"
#include "client/datasets/keyframe_selector.h"
#include "core/appearance/laser/scan_context.h"
#include "core/appearance/laser/scan_context_index.h"
#include "core/verification/laser/icp2d.h"

namespace loopmap {

struct LaserLoopEvalOptions {
  KeyframeSelectorOptions keyframes;
  ScanContextOptions descriptor;
  ScanContextIndexOptions index;
  Icp2dOptions icp;
  int exclude_recent = 50;
  double true_loop_m = 1.0;
  double false_loop_m = 2.0;
  int top_k = 5;
  // Default 3: candidates verified per query, each by an ICP (the report's
  // icp_ms_mean; bench/scan_context_bench's IcpPair).
  int verify_candidates = 3;
  // Default 0.35: candidates farther in descriptor distance are not verified.
  double max_descriptor_distance = 0.35;
  // Use only the first max_scans scans of the log (0 = all), for fast tests.
  int max_scans = 0;
};

struct PrPoint {
  double threshold = 0.0;
  double precision = 0.0;
  double recall = 0.0;
};

struct LaserLoopEvalReport {
  std::string log;
  int scans = 0;
  int keyframes = 0;
  int queries_with_loop = 0;  // Recall denominator.
  int detections = 0;         // Queries with an accepted candidate.
  int true_detections = 0;
  int ambiguous_detections = 0;
  int false_detections = 0;  // Definitely false (> false_loop_m).
  double average_precision = 0.0;
  double recall_at_full_precision = 0.0;
  double average_precision_strict = 0.0;  // Ambiguous counted as false.
  double recall_at_full_precision_strict = 0.0;
  double recall_at_1 = 0.0;
  double recall_at_5 = 0.0;
  int verified_true = 0, attempted_true = 0;    // ICP on true-loop candidates.
  int verified_false = 0, attempted_false = 0;  // ICP on definitely-false ones.
  double verification_success = 0.0;            // verified_true / attempted_true.
  // Accepted true detections: |t_icp - t_gt| and |theta_icp - theta_gt|.
  double translation_error_mean_m = 0.0, translation_error_median_m = 0.0;
  double translation_error_max_m = 0.0;
  double rotation_error_mean_deg = 0.0, rotation_error_median_deg = 0.0;
  double rotation_error_max_deg = 0.0;
  double time_p50_ms = 0.0, time_p99_ms = 0.0, time_max_ms = 0.0;
  double icp_ms_mean = 0.0;       // Per ICP call.
  std::vector<PrPoint> pr_curve;  // Descending threshold.
};

LaserLoopEvalReport EvaluateLaserLoops(const CarmenLog& log, const std::string& name,
                                       const LaserLoopEvalOptions& options = {});

// The report as one JSON object (PR curve included).
std::string LaserLoopEvalReportJson(const LaserLoopEvalReport& report);

}  // namespace loopmap

#endif  // LOOPMAP_CLIENT_DATASETS_LASER_LOOP_EVAL_H_
