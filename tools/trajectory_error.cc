#include "tools/trajectory_error.h"

#include <algorithm>
#include <cmath>

#include "Eigen/Core"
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

// The rigid 2-D motion that best maps `from` onto `to` (closed-form
// Procrustes: centroids, then the rotation of the cross terms), as
// to ~ R(angle) (from - from_centroid) + to_centroid.
struct RigidFit {
  double angle = 0, fx = 0, fy = 0, tx = 0, ty = 0;
  Eigen::Vector2d Apply(double x, double y) const {
    const double c = std::cos(angle), s = std::sin(angle);
    const double ax = x - fx, ay = y - fy;
    return {c * ax - s * ay + tx, s * ax + c * ay + ty};
  }
};

RigidFit FitRigid(const std::vector<Pose2>& from, const std::vector<Pose2>& to) {
  RigidFit fit;
  const size_t n = from.size();
  if (n == 0) return fit;
  for (size_t i = 0; i < n; ++i) {
    fit.fx += from[i].x, fit.fy += from[i].y, fit.tx += to[i].x, fit.ty += to[i].y;
  }
  fit.fx /= n, fit.fy /= n, fit.tx /= n, fit.ty /= n;
  double sxx = 0, sxy = 0;  // sum of dot and cross products of centred points
  for (size_t i = 0; i < n; ++i) {
    const double ax = from[i].x - fit.fx, ay = from[i].y - fit.fy;
    const double bx = to[i].x - fit.tx, by = to[i].y - fit.ty;
    sxx += ax * bx + ay * by;
    sxy += ax * by - ay * bx;
  }
  fit.angle = std::atan2(sxy, sxx);
  return fit;
}

// RMSE of `estimate` against `truth` after the best rigid 2-D alignment.
double AlignedRmse(const std::vector<Pose2>& estimate, const std::vector<Pose2>& truth) {
  const size_t n = estimate.size();
  if (n == 0) return 0.0;
  const RigidFit fit = FitRigid(estimate, truth);
  double sum_sq = 0;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d moved = fit.Apply(estimate[i].x, estimate[i].y);
    sum_sq += std::pow(moved.x() - truth[i].x, 2) + std::pow(moved.y() - truth[i].y, 2);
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

std::vector<Pose2> GroundTruthAlignedToMap(const std::vector<KeyframeLogRow>& rows,
                                           const FullGraph& graph) {
  std::vector<Pose2> truth = GroundTruthByNode(rows, graph);
  absl::flat_hash_map<int64_t, const KeyframeLogRow*> by_seq;
  for (const KeyframeLogRow& row : rows) by_seq[row.seq] = &row;
  std::vector<Pose2> estimates;
  for (const v1::GraphNode& node : graph.nodes) {
    auto it = by_seq.find(node.seq());
    if (it == by_seq.end() || !it->second->ground_truth) continue;
    estimates.push_back({node.pose().x(), node.pose().y(), node.pose().theta()});
  }
  const RigidFit fit = FitRigid(truth, estimates);
  for (Pose2& pose : truth) {
    const Eigen::Vector2d moved = fit.Apply(pose.x, pose.y);
    pose = {moved.x(), moved.y(), WrapAngle(pose.theta + fit.angle)};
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

ClosureTruth::ClosureTruth(const std::vector<KeyframeLogRow>& rows, const FullGraph& graph)
    : graph_(graph) {
  for (const KeyframeLogRow& row : rows) by_seq_[row.seq] = &row;
}

std::optional<double> ClosureTruth::Distance(const v1::Closure& closure) const {
  const auto query = static_cast<size_t>(closure.query_node());
  const auto matched = static_cast<size_t>(closure.matched_node());
  if (query >= graph_.nodes.size() || matched >= graph_.nodes.size()) return std::nullopt;
  auto a = by_seq_.find(graph_.nodes[query].seq());
  auto b = by_seq_.find(graph_.nodes[matched].seq());
  if (a == by_seq_.end() || b == by_seq_.end() || !a->second->ground_truth ||
      !b->second->ground_truth) {
    return std::nullopt;
  }
  return loopmap::Distance(*a->second->ground_truth, *b->second->ground_truth);
}

}  // namespace loopmap
