#include "core/graph/optimizer/path_covariance_search.h"

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "Eigen/Core"
#include "Eigen/LU"
#include "core/graph/optimizer/robust_se2_solver.h"

namespace loopmap {
namespace {

// Adjoint of T in SE(2), perturbations ordered (x, y, theta):
// T Exp(xi) T^-1 = Exp(Ad(T) xi).
Eigen::Matrix3d Adjoint(const Pose2& T) {
  const double c = std::cos(T.theta), s = std::sin(T.theta);
  Eigen::Matrix3d ad;
  ad << c, -s, T.y,  //
      s, c, -T.x,    //
      0.0, 0.0, 1.0;
  return ad;
}

}  // namespace

PathCovarianceSearch::PathCovarianceSearch(const Se2Problem& problem,
                                           const std::vector<Pose2>& estimate, int max_search_nodes)
    : problem_(problem), estimate_(estimate), max_search_nodes_(max_search_nodes) {
  const int n = problem.num_nodes();
  odometry_into_.assign(n, -1);
  covariance_.resize(problem.edges.size());
  for (size_t k = 0; k < problem.edges.size(); ++k) {
    const Se2Edge& edge = problem.edges[k];
    covariance_[k] = edge.information.inverse();
    if (IsOdometryEdge(edge) && odometry_into_[edge.to.value()] < 0) {
      odometry_into_[edge.to.value()] = static_cast<int>(k);
    }
  }
  in_graph_.assign(problem.edges.size(), 0);
  for (int k = 1; k < n; ++k) {
    if (odometry_into_[k] >= 0) in_graph_[odometry_into_[k]] = 1;
  }
  segment_.assign(n, 0);
  for (int k = 1; k < n; ++k) segment_[k] = segment_[k - 1] + (odometry_into_[k] < 0 ? 1 : 0);
  adjacency_.resize(n);
  node_epoch_.assign(n, 0);
  world_.resize(problem.edges.size());
  edge_from_.resize(problem.edges.size());
  edge_to_.resize(problem.edges.size());
  for (size_t k = 0; k < problem.edges.size(); ++k) {
    edge_from_[k] = static_cast<int>(problem.edges[k].from.value());
    edge_to_[k] = static_cast<int>(problem.edges[k].to.value());
    world_[k].to = edge_to_[k];
  }
  search_.resize(n);
}

void PathCovarianceSearch::AddLoop(int edge_index) {
  in_graph_[edge_index] = 1;
  const Se2Edge& edge = problem_.edges[edge_index];
  adjacency_[edge.from.value()].push_back(edge_index);
  adjacency_[edge.to.value()].push_back(edge_index);
}

void PathCovarianceSearch::RemoveLoop(int edge_index) {
  in_graph_[edge_index] = 0;
  const Se2Edge& edge = problem_.edges[edge_index];
  for (int node : {static_cast<int>(edge.from.value()), static_cast<int>(edge.to.value())}) {
    auto& list = adjacency_[node];
    list.erase(std::remove(list.begin(), list.end(), edge_index), list.end());
  }
}

void PathCovarianceSearch::ClearLoops() {
  for (std::vector<int>& list : adjacency_) {
    for (int edge_index : list) in_graph_[edge_index] = 0;
    list.clear();
  }
}

Eigen::Matrix3d PathCovarianceSearch::PathCovariance(int f, int t, int newest) {
  ++epoch_;
  IndexedFrontier& queue = frontier_;
  queue.Reset(problem_.num_nodes());
  SearchNode& source = search_[f];
  source.epoch = epoch_;
  source.done = 0;
  source.w00 = source.w11 = source.w02 = source.w12 = source.w22 = 0.0;
  source.dist = 0.0;
  source.parent_edge = -1;
  queue.Push(f, 0.0);
  int pops = 0;
  while (!queue.empty()) {
    // Named, not a structured binding: `relax` below captures k, which
    // clang accepts for bindings only from version 16.
    const std::pair<double, int> popped = queue.Pop();
    const double dist = popped.first;
    const int k = popped.second;
    SearchNode& node = search_[k];
    if (node.done == epoch_ || dist > node.dist) continue;
    node.done = epoch_;
    if (k == t) {
      const Eigen::Matrix3d W = PathW(f, t);
      Remember(f, t);
      return InFrameOf(t, W);
    }
    if (++pops > max_search_nodes_) break;
    auto relax = [&](int edge_index, int next) {
      if (next > newest) return;
      SearchNode& to = search_[next];
      if (to.epoch == epoch_ && to.done == epoch_) return;
      const Eigen::Matrix3d& C = WorldCovariance(edge_index);
      const double w00 = node.w00 + C(0, 0), w11 = node.w11 + C(1, 1);
      const double w02 = node.w02 + C(0, 2), w12 = node.w12 + C(1, 2);
      const double w22 = node.w22 + C(2, 2);
      const Pose2& p = estimate_[next];
      const double d = w00 + w11 + 2.0 * (p.x * w12 - p.y * w02) + w22 * (p.x * p.x + p.y * p.y);
      if (to.epoch != epoch_ || d < to.dist) {
        to.epoch = epoch_;
        to.done = 0;
        to.dist = d;
        to.w00 = w00;
        to.w11 = w11;
        to.w02 = w02;
        to.w12 = w12;
        to.w22 = w22;
        to.parent = k;
        to.parent_edge = edge_index;
        queue.Push(next, d);
      }
    };
    if (k > 0 && odometry_into_[k] >= 0) relax(odometry_into_[k], k - 1);
    if (k + 1 < problem_.num_nodes() && odometry_into_[k + 1] >= 0) {
      relax(odometry_into_[k + 1], k + 1);
    }
    for (int edge_index : adjacency_[k]) {
      relax(edge_index,
            edge_from_[edge_index] == k ? edge_to_[edge_index] : edge_from_[edge_index]);
    }
  }
  // Not reached within the cap (or disconnected): the odometry chain.
  return ChainCovariance(f, t);
}

Eigen::Matrix3d PathCovarianceSearch::PathW(int f, int t) {
  path_.clear();
  for (int k = t; k != f; k = search_[k].parent) path_.push_back(search_[k].parent_edge);
  Eigen::Matrix3d W = Eigen::Matrix3d::Zero();
  for (auto it = path_.rbegin(); it != path_.rend(); ++it) W = W + WorldCovariance(*it);
  return W;
}

Eigen::Matrix3d PathCovarianceSearch::ChainCovariance(int f, int t) {
  Eigen::Matrix3d W;
  if (!ChainW(f, t, &W)) return 1e12 * Eigen::Matrix3d::Identity();
  return InFrameOf(t, W);
}

bool PathCovarianceSearch::ChainW(int a, int b, Eigen::Matrix3d* W) {
  const int lo = std::min(a, b), hi = std::max(a, b);
  if (segment_[lo] != segment_[hi]) return false;
  if (prefix_valid_ <= hi) {
    if (prefix_.empty()) prefix_.resize(problem_.num_nodes());
    prefix_[0].setZero();
    for (int k = std::max(prefix_valid_, 1); k <= hi; ++k) {
      prefix_[k] = prefix_[k - 1];
      if (odometry_into_[k] >= 0) prefix_[k] += WorldCovariance(odometry_into_[k]);
    }
    prefix_valid_ = hi + 1;
  }
  *W = prefix_[hi] - prefix_[lo];
  return true;
}

void PathCovarianceSearch::Remember(int f, int t) {
  RememberedPath& slot = remembered_[next_remembered_];
  next_remembered_ = (next_remembered_ + 1) % kRememberedPaths;
  slot.from = f;
  slot.to = t;
  slot.edges = path_;  // Reuses the slot's memory.
}

const Eigen::Matrix3d& PathCovarianceSearch::WorldCovariance(int edge_index) {
  WorldCov& world = world_[edge_index];
  if (world.epoch < node_epoch_[world.to]) {
    const Eigen::Matrix3d A = Adjoint(estimate_[world.to]);
    world.W = A * covariance_[edge_index] * A.transpose();
    world.epoch = estimate_epoch_;
  }
  return world.W;
}

Eigen::Matrix3d PathCovarianceSearch::InFrameOf(int t, const Eigen::Matrix3d& W) const {
  const Eigen::Matrix3d A = Adjoint(Inverse(estimate_[t]));
  return A * W * A.transpose();
}

void PathCovarianceSearch::Changed(int from) {
  ++estimate_epoch_;
  for (int k = from; k < problem_.num_nodes(); ++k) node_epoch_[k] = estimate_epoch_;
  prefix_valid_ = std::min(prefix_valid_, from);
}

}  // namespace loopmap
