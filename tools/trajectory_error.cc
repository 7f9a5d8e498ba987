#include "tools/trajectory_error.h"

#include <algorithm>
#include <cmath>

#include "absl/container/flat_hash_map.h"

namespace loopmap {
namespace {

struct Anchors {
  Pose2 T_gt0_inv;
  Pose2 T_odom0_inv;
  bool valid = false;
};

Anchors FirstAnchors(const std::vector<KeyframeLogRow>& rows) {
  Anchors anchors;
  for (const KeyframeLogRow& row : rows) {
    if (!row.ground_truth) continue;
    anchors.T_gt0_inv = Inverse(*row.ground_truth);
    anchors.T_odom0_inv = Inverse(row.odom);
    anchors.valid = true;
    break;
  }
  return anchors;
}

// RMSE of `estimate` against `truth` after the best rigid 2-D alignment
// (closed-form Procrustes: centroids, then the rotation of the cross terms).
double AlignedRmse(const std::vector<Pose2>& estimate, const std::vector<Pose2>& truth) {
  const size_t n = estimate.size();
  if (n == 0) return 0.0;
  double ex = 0, ey = 0, tx = 0, ty = 0;
  for (size_t i = 0; i < n; ++i) {
    ex += estimate[i].x, ey += estimate[i].y, tx += truth[i].x, ty += truth[i].y;
  }
  ex /= n, ey /= n, tx /= n, ty /= n;
  double sxx = 0, sxy = 0;  // sum of dot and cross products of centred points
  for (size_t i = 0; i < n; ++i) {
    const double ax = estimate[i].x - ex, ay = estimate[i].y - ey;
    const double bx = truth[i].x - tx, by = truth[i].y - ty;
    sxx += ax * bx + ay * by;
    sxy += ax * by - ay * bx;
  }
  const double angle = std::atan2(sxy, sxx);
  const double c = std::cos(angle), s = std::sin(angle);
  double sum_sq = 0;
  for (size_t i = 0; i < n; ++i) {
    const double ax = estimate[i].x - ex, ay = estimate[i].y - ey;
    const double dx = c * ax - s * ay - (truth[i].x - tx);
    const double dy = s * ax + c * ay - (truth[i].y - ty);
    sum_sq += dx * dx + dy * dy;
  }
  return std::sqrt(sum_sq / n);
}

}  // namespace

std::vector<Pose2> GroundTruthByNode(const std::vector<KeyframeLogRow>& rows,
                                     const FullGraph& graph) {
  std::vector<Pose2> truth;
  const Anchors anchors = FirstAnchors(rows);
  if (!anchors.valid) return truth;
  absl::flat_hash_map<int64_t, const KeyframeLogRow*> by_seq;
  for (const KeyframeLogRow& row : rows) by_seq[row.seq] = &row;
  for (const v1::GraphNode& node : graph.nodes) {
    auto it = by_seq.find(node.seq());
    if (it == by_seq.end() || !it->second->ground_truth) continue;
    truth.push_back(Compose(anchors.T_gt0_inv, *it->second->ground_truth));
  }
  return truth;
}

TrajectoryError ComputeTrajectoryError(const std::vector<KeyframeLogRow>& rows,
                                       const FullGraph& graph) {
  TrajectoryError error;
  const Anchors anchors = FirstAnchors(rows);
  if (!anchors.valid) return error;
  absl::flat_hash_map<int64_t, const KeyframeLogRow*> by_seq;
  for (const KeyframeLogRow& row : rows) by_seq[row.seq] = &row;
  double odometry_sq = 0, map_sq = 0;
  std::vector<Pose2> truths, odometries, estimates;
  for (const v1::GraphNode& node : graph.nodes) {
    auto it = by_seq.find(node.seq());
    if (it == by_seq.end() || !it->second->ground_truth) continue;
    const Pose2 truth = Compose(anchors.T_gt0_inv, *it->second->ground_truth);
    const Pose2 odometry = Compose(anchors.T_odom0_inv, it->second->odom);
    const Pose2 estimate{node.pose().x(), node.pose().y(), node.pose().theta()};
    truths.push_back(truth);
    odometries.push_back(odometry);
    estimates.push_back(estimate);
    const double e_odom = Distance(truth, odometry);
    const double e_map = Distance(truth, estimate);
    odometry_sq += e_odom * e_odom;
    map_sq += e_map * e_map;
    error.odometry_max_m = std::max(error.odometry_max_m, e_odom);
    error.map_max_m = std::max(error.map_max_m, e_map);
    ++error.compared;
  }
  if (error.compared > 0) {
    error.odometry_rmse_m = std::sqrt(odometry_sq / error.compared);
    error.map_rmse_m = std::sqrt(map_sq / error.compared);
    error.odometry_aligned_rmse_m = AlignedRmse(odometries, truths);
    error.map_aligned_rmse_m = AlignedRmse(estimates, truths);
  }
  return error;
}

}  // namespace loopmap
