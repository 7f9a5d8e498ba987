#include "client/datasets/laser_loop_eval.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <utility>

#include "base/json_number.h"
#include "base/strong_id.h"

namespace loopmap {
namespace {

enum class Label { kTrue, kAmbiguous, kFalse };

struct Detection {
  double score;
  Label label;
};

struct Keyframe {
  const CarmenScan* scan;
  ScanContext descriptor;
  LaserPoints points;
};

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(std::ceil(p * v.size())) - 1);
  return v[p <= 0 ? 0 : k];
}

double Mean(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / v.size();
}

// AP, recall at 100 % precision and the curve; `strict` counts ambiguous
// detections as false. Equal scores are one threshold step.
void PrecisionRecall(std::vector<Detection> d, int positives, bool strict, double* ap,
                     double* recall_full, std::vector<PrPoint>* curve) {
  std::sort(d.begin(), d.end(),
            [](const Detection& a, const Detection& b) { return a.score > b.score; });
  int tp = 0, fp = 0;
  double last_recall = 0.0;
  *ap = 0.0;
  *recall_full = 0.0;
  for (size_t i = 0; i < d.size();) {
    size_t j = i;
    int step_tp = 0;
    for (; j < d.size() && d[j].score == d[i].score; ++j) {
      if (d[j].label == Label::kTrue) {
        ++tp;
        ++step_tp;
      } else if (d[j].label == Label::kFalse || strict) {
        ++fp;
      }
    }
    const double precision = tp + fp > 0 ? static_cast<double>(tp) / (tp + fp) : 1.0;
    const double recall = positives > 0 ? static_cast<double>(tp) / positives : 0.0;
    *ap += (recall - last_recall) * precision;
    last_recall = recall;
    if (fp == 0) *recall_full = recall;
    if (curve != nullptr) curve->push_back({d[i].score, precision, recall});
    i = j;
  }
}

}  // namespace

LaserLoopEvalReport EvaluateLaserLoops(const CarmenLog& log, const std::string& name,
                                       const LaserLoopEvalOptions& o) {
  using Clock = std::chrono::steady_clock;
  LaserLoopEvalReport report;
  report.log = name;
  const size_t n_scans =
      o.max_scans > 0 ? std::min<size_t>(o.max_scans, log.scans.size()) : log.scans.size();
  report.scans = static_cast<int>(n_scans);
  KeyframeSelector selector(o.keyframes);
  std::vector<Keyframe> keyframes;
  std::vector<double> times_ms, icp_ms;
  std::vector<Detection> detections;
  std::vector<double> t_err, r_err;
  int hit1 = 0, hit5 = 0;
  ScanContextIndex index(o.index);

  for (size_t s = 0; s < n_scans; ++s) {
    const CarmenScan& scan = log.scans[s];
    if (!selector.Offer(scan.T_odom_robot)) continue;
    const int i = static_cast<int>(keyframes.size());
    const Clock::time_point start = Clock::now();
    absl::StatusOr<ScanContext> sc = MakeScanContext(scan.scan.angle_min, scan.scan.angle_increment,
                                                     scan.scan.ranges, o.descriptor);
    if (!sc.ok()) continue;  // Only for invalid options; never on these logs.
    Keyframe kf{&scan, *sc,
                ScanToPoints(scan.scan.angle_min, scan.scan.angle_increment, scan.scan.ranges)};
    const int last_allowed = i - 1 - o.exclude_recent;
    std::vector<ScanContextIndex::Match> matches;
    if (last_allowed >= 0) {
      matches = index.Query(kf.descriptor, static_cast<size_t>(o.top_k),
                            [last_allowed](NodeId id) { return id.value() <= last_allowed; });
    }
    // Verification.
    int best = -1;
    double best_score = 0.0;
    Pose2 best_T;
    double icp_total_ms = 0.0;
    std::vector<std::pair<int, Icp2dResult>> verified;
    for (int c = 0; c < std::min<int>(o.verify_candidates, matches.size()); ++c) {
      if (matches[c].distance > o.max_descriptor_distance) break;
      const int j = static_cast<int>(matches[c].id.value());
      const Clock::time_point icp_start = Clock::now();
      Icp2dResult r = RegisterScans(keyframes[j].points, kf.points,
                                    {0.0, 0.0, matches[c].yaw_candidate_query_rad}, o.icp);
      const double ms = std::chrono::duration<double, std::milli>(Clock::now() - icp_start).count();
      icp_ms.push_back(ms);
      icp_total_ms += ms;
      if (r.accepted && r.overlap_ratio > best_score) {
        best = j;
        best_score = r.overlap_ratio;
        best_T = r.T_reference_sensor;
      }
      verified.push_back({j, std::move(r)});
    }
    times_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - start).count());
    (void)icp_total_ms;

    // Scoring against ground truth (outside the timed section).
    auto gt_distance = [&](int j) {
      return Distance(keyframes[j].scan->T_world_robot, scan.T_world_robot);
    };
    auto label_of = [&](int j) {
      const double d = gt_distance(j);
      return d < o.true_loop_m    ? Label::kTrue
             : d > o.false_loop_m ? Label::kFalse
                                  : Label::kAmbiguous;
    };
    bool has_loop = false;
    for (int j = 0; j <= last_allowed && !has_loop; ++j) has_loop = gt_distance(j) < o.true_loop_m;
    if (has_loop) {
      ++report.queries_with_loop;
      for (size_t r = 0; r < matches.size() && r < 5; ++r) {
        if (label_of(static_cast<int>(matches[r].id.value())) == Label::kTrue) {
          if (r == 0) ++hit1;
          ++hit5;
          break;
        }
      }
    }
    for (const auto& [j, r] : verified) {
      const Label l = label_of(j);
      if (l == Label::kTrue) {
        ++report.attempted_true;
        report.verified_true += r.accepted;
      } else if (l == Label::kFalse) {
        ++report.attempted_false;
        report.verified_false += r.accepted;
      }
    }
    if (best >= 0) {
      const Label l = label_of(best);
      detections.push_back({best_score, l});
      ++report.detections;
      if (l == Label::kTrue) {
        ++report.true_detections;
        const Pose2 T_gt = Between(keyframes[best].scan->T_world_robot, scan.T_world_robot);
        t_err.push_back(std::hypot(best_T.x - T_gt.x, best_T.y - T_gt.y));
        r_err.push_back(std::abs(WrapAngle(best_T.theta - T_gt.theta)) * 180.0 / std::numbers::pi);
      } else if (l == Label::kAmbiguous) {
        ++report.ambiguous_detections;
      } else {
        ++report.false_detections;
      }
    }
    index.Add(NodeId(i), kf.descriptor);
    keyframes.push_back(std::move(kf));
  }
  report.keyframes = static_cast<int>(keyframes.size());
  PrecisionRecall(detections, report.queries_with_loop, false, &report.average_precision,
                  &report.recall_at_full_precision, &report.pr_curve);
  PrecisionRecall(detections, report.queries_with_loop, true, &report.average_precision_strict,
                  &report.recall_at_full_precision_strict, nullptr);
  if (report.queries_with_loop > 0) {
    report.recall_at_1 = static_cast<double>(hit1) / report.queries_with_loop;
    report.recall_at_5 = static_cast<double>(hit5) / report.queries_with_loop;
  }
  if (report.attempted_true > 0) {
    report.verification_success = static_cast<double>(report.verified_true) / report.attempted_true;
  }
  report.translation_error_mean_m = Mean(t_err);
  report.translation_error_median_m = Percentile(t_err, 0.5);
  report.translation_error_max_m =
      t_err.empty() ? 0.0 : *std::max_element(t_err.begin(), t_err.end());
  report.rotation_error_mean_deg = Mean(r_err);
  report.rotation_error_median_deg = Percentile(r_err, 0.5);
  report.rotation_error_max_deg =
      r_err.empty() ? 0.0 : *std::max_element(r_err.begin(), r_err.end());
  report.time_p50_ms = Percentile(times_ms, 0.5);
  report.time_p99_ms = Percentile(times_ms, 0.99);
  report.time_max_ms = times_ms.empty() ? 0.0 : *std::max_element(times_ms.begin(), times_ms.end());
  report.icp_ms_mean = Mean(icp_ms);
  return report;
}

std::string LaserLoopEvalReportJson(const LaserLoopEvalReport& r) {
  nlohmann::ordered_json curve = nlohmann::ordered_json::array();
  for (const PrPoint& p : r.pr_curve) {
    curve.push_back({JsonNumber(p.threshold), JsonNumber(p.precision), JsonNumber(p.recall)});
  }
  const nlohmann::ordered_json out = {
      {"log", r.log},
      {"scans", r.scans},
      {"keyframes", r.keyframes},
      {"queries_with_loop", r.queries_with_loop},
      {"detections", r.detections},
      {"true_detections", r.true_detections},
      {"ambiguous_detections", r.ambiguous_detections},
      {"false_detections_over_2m", r.false_detections},
      {"average_precision", JsonNumber(r.average_precision)},
      {"recall_at_100_precision", JsonNumber(r.recall_at_full_precision)},
      {"average_precision_strict", JsonNumber(r.average_precision_strict)},
      {"recall_at_100_precision_strict", JsonNumber(r.recall_at_full_precision_strict)},
      {"recall_at_1", JsonNumber(r.recall_at_1)},
      {"recall_at_5", JsonNumber(r.recall_at_5)},
      {"verification_success", JsonNumber(r.verification_success)},
      {"verified_true", r.verified_true},
      {"attempted_true", r.attempted_true},
      {"verified_false", r.verified_false},
      {"attempted_false", r.attempted_false},
      {"translation_error_m",
       {{"mean", JsonNumber(r.translation_error_mean_m)},
        {"median", JsonNumber(r.translation_error_median_m)},
        {"max", JsonNumber(r.translation_error_max_m)}}},
      {"rotation_error_deg",
       {{"mean", JsonNumber(r.rotation_error_mean_deg)},
        {"median", JsonNumber(r.rotation_error_median_deg)},
        {"max", JsonNumber(r.rotation_error_max_deg)}}},
      {"time_per_keyframe_ms",
       {{"p50", JsonNumber(r.time_p50_ms)},
        {"p99", JsonNumber(r.time_p99_ms)},
        {"max", JsonNumber(r.time_max_ms)}}},
      {"icp_ms_mean", JsonNumber(r.icp_ms_mean)},
      {"pr_curve_threshold_precision_recall", std::move(curve)}};
  return DumpJson(out);
}

}  // namespace loopmap
