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
  for (const v1::GraphNode& node : graph.nodes) {
    auto it = by_seq.find(node.seq());
    if (it == by_seq.end() || !it->second->ground_truth) continue;
    const Pose2 truth = Compose(anchors.T_gt0_inv, *it->second->ground_truth);
    const Pose2 odometry = Compose(anchors.T_odom0_inv, it->second->odom);
    const Pose2 estimate{node.pose().x(), node.pose().y(), node.pose().theta()};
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
  }
  return error;
}

}  // namespace loopmap
