#include "core/graph/optimizer/incremental_loop_gate.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <functional>
#include <utility>
#include <vector>

#include "Eigen/Core"
#include "Eigen/LU"
#include "absl/strings/str_format.h"
#include "core/graph/optimizer/indexed_frontier.h"
#include "core/graph/optimizer/robust_se2_solver.h"
#include "core/graph/optimizer/se2_gauss_newton.h"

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

// The walk's mutable state: estimate, adjacency of the accepted graph, the
// re-solves' Se2GaussNewton, the search's scratch.
class Walk {
 public:
  Walk(const Se2Problem& problem, const IncrementalLoopGateOptions& options)
      : problem_(problem), options_(options) {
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
    estimate_.resize(n);
    estimate_[0] = problem.poses[0];
    node_epoch_.assign(n, 0);
    ChainFrom(0);
    Changed(0);
    held_.assign(n, false);
    loop_window_epoch_.assign(problem.edges.size(), 0);
    edge_chi2_.assign(problem.edges.size(), 0.0);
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

  // Valid up to the last EnsureChained: nodes past the solved graph follow
  // odometry from its newest node, chained only when the walk reaches them
  // (re-chaining the whole tail after each of ~70 re-solves was ~5 % of the
  // walk on M3500).
  const std::vector<Pose2>& estimate() const { return estimate_; }
  void EnsureChained(int upto) {
    for (int k = chained_upto_ + 1; k <= upto; ++k) {
      const int e = odometry_into_[k];
      estimate_[k] =
          e < 0 ? estimate_[k - 1] : Compose(estimate_[k - 1], problem_.edges[e].T_from_to);
    }
    chained_upto_ = std::max(chained_upto_, upto);
  }
  int resolves() const { return resolves_; }
  int64_t freed_nodes() const { return freed_nodes_; }
  double variance_factor() const { return variance_factor_; }

  // Covariance of X_f^-1 X_t (right perturbation in t's frame) along the
  // least-uncertain path over odometry and accepted loops among nodes <= newest.
  //
  // First-order propagation along a path, Sigma_next = A Sigma_k A^T + C'
  // with A = Ad(X_next^-1 X_k), is a plain sum in world perturbations:
  // W = Ad(X) Sigma Ad(X)^T grows by Ad(X_b) C_e Ad(X_b)^T per edge e = a -> b
  // (its covariance C_e is in b's frame), whichever way it is walked. The
  // search therefore adds cached 3x3 matrices and needs no trigonometry; the
  // key, the translation variance in the node's own frame, is
  // tr(W_tt) + 2 (p_x w_y - p_y w_x) + W_thth |p|^2 for the node at p, with
  // w = W_t,theta (the lever arm p couples heading into position).
  //
  // A search node keeps only the five entries of W the key reads and its
  // predecessor; the winner's W is summed again along its path, in the same
  // order, so it is bit for bit the W a search carrying all nine entries
  // finds (a node then fits one cache line: ~1.6k nodes are settled per
  // search for a false loop between far places on M3500).
  Eigen::Matrix3d PathCovariance(int f, int t, int newest) {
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
      if (++pops > options_.max_search_nodes) break;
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

  // The world-frame covariance of the search's path from f to t, summed
  // from f as the search added it.
  Eigen::Matrix3d PathW(int f, int t) {
    path_.clear();
    for (int k = t; k != f; k = search_[k].parent) path_.push_back(search_[k].parent_edge);
    Eigen::Matrix3d W = Eigen::Matrix3d::Zero();
    for (auto it = path_.rbegin(); it != path_.rend(); ++it) W = W + WorldCovariance(*it);
    return W;
  }

  // Covariance of X_f^-1 X_t along the odometry chain, in O(1): prefix sums
  // of the world-frame step covariances (see PathCovariance) at the current
  // estimate, extended only as far as asked (a re-solve changes the whole
  // suffix from its window on, and the walk asks only up to its newest node:
  // rebuilding to the end after each of ~70 re-solves was ~10 % of the walk
  // on M3500).
  Eigen::Matrix3d ChainCovariance(int f, int t) {
    Eigen::Matrix3d W;
    if (!ChainW(f, t, &W)) return 1e12 * Eigen::Matrix3d::Identity();
    return InFrameOf(t, W);
  }

  // Calls rejects(Sigma_ft) with the covariance of X_f^-1 X_t along each
  // remembered search path whose ends are within kNearbyNodes of f and t,
  // extended to them along odometry, until it returns true; returns whether
  // it did. Why: any path's covariance bounds the relative pose's marginal
  // covariance from above (to first order: more independent edges only
  // shrink it), so a loop inconsistent with one path is inconsistent with
  // the graph, and the search for the least-uncertain path can be skipped.
  // The members of a group of false loops (consecutive pairs between two
  // places) each needed that search, ~1.5k nodes settled apiece on M3500;
  // the path found for one member, extended by a step at each end, rejects
  // the next.
  template <typename Rejects>
  bool RejectedByNearbyPath(int f, int t, Rejects rejects) {
    for (const RememberedPath& path : remembered_) {
      if (path.edges.empty()) continue;
      for (const bool flipped : {false, true}) {
        const int from = flipped ? path.to : path.from, to = flipped ? path.from : path.to;
        if (std::abs(from - f) > kNearbyNodes || std::abs(to - t) > kNearbyNodes) continue;
        Eigen::Matrix3d head, tail;
        if (!ChainW(f, from, &head) || !ChainW(to, t, &tail)) continue;
        // A loop of the path that has left the graph since (a burst
        // rejection) makes it no path of the graph.
        if (!std::all_of(path.edges.begin(), path.edges.end(),
                         [&](int edge_index) { return in_graph_[edge_index] != 0; })) {
          continue;
        }
        Eigen::Matrix3d W = head + tail;
        for (int edge_index : path.edges) W += WorldCovariance(edge_index);
        if (rejects(InFrameOf(t, W))) return true;
      }
    }
    return false;
  }

  void AddLoop(int edge_index) {
    AddAdjacency(edge_index);
    accepted_loops_.push_back(edge_index);
    SetEdgeChi2(edge_index, Se2EdgeChi2(problem_.edges[edge_index], estimate_));
  }

  void RemoveLoop(int edge_index) {
    in_graph_[edge_index] = 0;
    const Se2Edge& edge = problem_.edges[edge_index];
    for (int node : {static_cast<int>(edge.from.value()), static_cast<int>(edge.to.value())}) {
      auto& list = adjacency_[node];
      list.erase(std::remove(list.begin(), list.end(), edge_index), list.end());
    }
    accepted_loops_.erase(std::remove(accepted_loops_.begin(), accepted_loops_.end(), edge_index),
                          accepted_loops_.end());
    SetEdgeChi2(edge_index, 0.0);
  }

  // Warm least squares over odometry up to `newest` and the accepted loops,
  // with the nodes before `oldest_free` (and node 0, the gauge) held
  // constant. The problem holds only the edges touching a free node, so its
  // cost (set-up, ordering, factorisation) scales with the free part.
  absl::Status Resolve(int newest, int oldest_free, bool update_variance_factor) {
    for (int k = solved_upto_ + 1; k <= newest; ++k) {  // Odometry joining the graph.
      if (odometry_into_[k] < 0) continue;
      ++graph_edges_;
      SetEdgeChi2(odometry_into_[k], Se2EdgeChi2(problem_.edges[odometry_into_[k]], estimate_));
    }
    solved_upto_ = std::max(solved_upto_, newest);
    oldest_free = std::max(oldest_free, 1);
    freed_nodes_ += newest - oldest_free + 1;
    std::vector<int> window_edges;
    ++window_epoch_;
    for (int k = oldest_free; k <= newest; ++k) {
      if (odometry_into_[k] >= 0) window_edges.push_back(odometry_into_[k]);
      for (int edge_index : adjacency_[k]) {
        if (loop_window_epoch_[edge_index] == window_epoch_) continue;
        loop_window_epoch_[edge_index] = window_epoch_;
        window_edges.push_back(edge_index);
      }
    }
    std::fill(held_.begin(), held_.end(), false);
    for (int k = 0; k < oldest_free; ++k) held_[k] = true;
    Se2GaussNewtonOptions solver;
    solver.max_iterations = options_.resolve_max_iterations;
    solver.function_tolerance = 1e-6;
    solver.parameter_tolerance = 1e-8;  // Ceres' defaults, as before.
    solver.gradient_tolerance = 1e-10;
    absl::StatusOr<Se2GaussNewtonSummary> solved =
        gauss_newton_.Solve(problem_.edges, window_edges, held_, solver, &estimate_);
    if (!solved.ok()) return solved.status();
    chained_upto_ = solved_upto_;  // The tail is chained again on demand.
    Changed(oldest_free);
    ++resolves_;
    // A posteriori variance factor over the whole accepted graph (the solve
    // saw only its free part; the other edges' chi2 is cached), shrunk
    // toward the prior while the graph has little redundancy. Only a full
    // re-solve's is an optimum's (see windowed_resolves).
    for (int edge_index : window_edges) {
      SetEdgeChi2(edge_index, Se2EdgeChi2(problem_.edges[edge_index], estimate_));
    }
    const double chi2 = chi2_total_;
    const int edges = graph_edges_ + static_cast<int>(accepted_loops_.size());
    const double dof = std::max(0, 3 * edges - 3 * solved_upto_);
    const double k0 = options_.variance_factor_prior_dof;
    if (update_variance_factor) {
      variance_factor_ = std::clamp((chi2 + k0 * options_.variance_factor_prior) / (dof + k0),
                                    options_.min_variance_factor, options_.variance_factor_prior);
    }
    return absl::OkStatus();
  }

  void SetEstimate(const std::vector<Pose2>& poses) {
    estimate_ = poses;
    chained_upto_ = problem_.num_nodes() - 1;
    Changed(0);
  }
  void ClearAdjacency() {
    for (std::vector<int>& list : adjacency_) {
      for (int edge_index : list) in_graph_[edge_index] = 0;
      list.clear();
    }
  }
  void AddAdjacency(int edge_index) {
    in_graph_[edge_index] = 1;
    const Se2Edge& edge = problem_.edges[edge_index];
    adjacency_[edge.from.value()].push_back(edge_index);
    adjacency_[edge.to.value()].push_back(edge_index);
  }
  struct Saved {
    std::vector<Pose2> poses;
    int chained_upto = 0;
  };
  Saved Snapshot() const { return {estimate_, chained_upto_}; }
  // Back to a snapshot taken before the last Resolve (the graph's edges may
  // have changed since: the cached chi2 is rebuilt). Past the chained part
  // both hold the same stale poses, so the first difference is the
  // Resolve's.
  void Restore(Saved saved) {
    int first = 0;  // The last Resolve changed a suffix.
    while (first < problem_.num_nodes() && SamePose(saved.poses[first], estimate_[first])) {
      ++first;
    }
    estimate_ = std::move(saved.poses);
    chained_upto_ = saved.chained_upto;
    Changed(first);
    for (int k = 1; k <= solved_upto_; ++k) {
      if (odometry_into_[k] < 0) continue;
      SetEdgeChi2(odometry_into_[k], Se2EdgeChi2(problem_.edges[odometry_into_[k]], estimate_));
    }
    for (int edge_index : accepted_loops_) {
      SetEdgeChi2(edge_index, Se2EdgeChi2(problem_.edges[edge_index], estimate_));
    }
  }

 private:
  // World-frame covariance of the odometry chain between a and b (prefix
  // sums, see ChainCovariance); false when no chain joins them.
  bool ChainW(int a, int b, Eigen::Matrix3d* W) {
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

  // Keeps the path the search just found (path_) in place of the oldest.
  void Remember(int f, int t) {
    RememberedPath& slot = remembered_[next_remembered_];
    next_remembered_ = (next_remembered_ + 1) % kRememberedPaths;
    slot.from = f;
    slot.to = t;
    slot.edges = path_;  // Reuses the slot's memory.
  }

  void SetEdgeChi2(int edge_index, double chi2) {
    chi2_total_ += chi2 - edge_chi2_[edge_index];
    edge_chi2_[edge_index] = chi2;
  }

  // Ad(X_b) C_e Ad(X_b)^T for edge e = a -> b at the current estimate.
  const Eigen::Matrix3d& WorldCovariance(int edge_index) {
    WorldCov& world = world_[edge_index];
    if (world.epoch < node_epoch_[world.to]) {
      const Eigen::Matrix3d A = Adjoint(estimate_[world.to]);
      world.W = A * covariance_[edge_index] * A.transpose();
      world.epoch = estimate_epoch_;
    }
    return world.W;
  }

  // A world-frame covariance W expressed in node t's frame.
  Eigen::Matrix3d InFrameOf(int t, const Eigen::Matrix3d& W) const {
    const Eigen::Matrix3d A = Adjoint(Inverse(estimate_[t]));
    return A * W * A.transpose();
  }

  // The estimate of nodes >= from changed (every change is a suffix: a
  // re-solve frees [oldest_free, newest] and re-chains what follows), so the
  // caches of the prefix before it stay valid.
  void Changed(int from) {
    ++estimate_epoch_;
    for (int k = from; k < problem_.num_nodes(); ++k) node_epoch_[k] = estimate_epoch_;
    prefix_valid_ = std::min(prefix_valid_, from);
  }
  static bool SamePose(const Pose2& a, const Pose2& b) {
    return a.x == b.x && a.y == b.y && a.theta == b.theta;
  }

  // Chains odometry after node `from` (the part no solve has seen).
  void ChainFrom(int from) {
    chained_upto_ = from;
    EnsureChained(problem_.num_nodes() - 1);
  }

  const Se2Problem& problem_;
  const IncrementalLoopGateOptions& options_;
  std::vector<int> odometry_into_;  // Edge index of (k-1 -> k), or -1.
  std::vector<int> segment_;        // Odometry-connected run of each node.
  std::vector<Eigen::Matrix3d> covariance_;
  std::vector<std::vector<int>> adjacency_;  // Accepted loops per node.
  // Per edge: a search may cross it (odometry into a node, accepted loops).
  std::vector<char> in_graph_;
  std::vector<Pose2> estimate_;
  int chained_upto_ = 0;    // estimate_ is current for nodes <= this.
  std::vector<bool> held_;  // Resolve's held nodes.
  Se2GaussNewton gauss_newton_;
  std::vector<int> accepted_loops_;
  // e^T Omega e per edge of the accepted graph at the estimate, and its sum
  // (for the variance factor without a pass over the whole graph).
  std::vector<double> edge_chi2_;
  double chi2_total_ = 0.0;
  int graph_edges_ = 0;                 // Odometry edges among nodes <= solved_upto_.
  std::vector<int> loop_window_epoch_;  // Resolve's dedupe of loops.
  int window_epoch_ = 0;
  int solved_upto_ = 0;
  int resolves_ = 0;
  int64_t freed_nodes_ = 0;
  double variance_factor_ = options_.variance_factor_prior;
  // Caches of the estimate: estimate_epoch_ counts its changes, node_epoch_
  // stamps each node's last one; a cache computed at an epoch >= its nodes'
  // stamps is valid.
  int estimate_epoch_ = 0;
  std::vector<int> node_epoch_;
  // Per edge (WorldCovariance), W and its epoch together so a search step
  // touches one or two cache lines per edge, and the edge's nodes in compact
  // arrays (a search reads no Se2Edge).
  struct WorldCov {
    Eigen::Matrix3d W;
    int epoch = 0;
    int to = 0;  // The edge's `to` node, whose pose W depends on.
  };
  std::vector<WorldCov> world_;
  std::vector<int> edge_from_, edge_to_;
  std::vector<Eigen::Matrix3d> prefix_;  // ChainCovariance's prefix sums.
  int prefix_valid_ = 0;                 // prefix_[k] is valid for k < prefix_valid_.
  // Dijkstra scratch, reused across searches (epoch-stamped).
  // Per node: the key's entries of W and the key of the best path so far
  // (valid when epoch == epoch_), settled when done == epoch_. One cache
  // line: a relaxation touches it whole.
  struct alignas(64) SearchNode {
    double w00 = 0.0, w11 = 0.0, w02 = 0.0, w12 = 0.0, w22 = 0.0;  // Of W.
    double dist = 0.0;
    int epoch = 0, done = 0;
    int parent = -1, parent_edge = -1;  // Predecessor on the best path.
  };
  std::vector<SearchNode> search_;
  IndexedFrontier frontier_;
  std::vector<int> path_;  // PathW's scratch.
  // The last searches' paths (RejectedByNearbyPath). Four: a group of false
  // loops arrives together; a slot's memory is reused.
  static constexpr int kRememberedPaths = 4;
  // How far a loop's ends may be from a remembered path's to try it: the
  // odometry added at both ends loosens the test, and a group's members are
  // consecutive pairs.
  static constexpr int kNearbyNodes = 20;
  struct RememberedPath {
    int from = -1, to = -1;
    std::vector<int> edges;
  };
  std::array<RememberedPath, kRememberedPaths> remembered_;
  int next_remembered_ = 0;
  int epoch_ = 0;
};

}  // namespace

absl::Status IncrementalLoopGateOptions::Validate() const {
  if (!(accept_chi2 > 0.0) || !(resolve_chi2 >= 0.0) || !(quarantine_chi2 > 0.0)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "IncrementalLoopGateOptions: accept_chi2 (%g) and quarantine_chi2 (%g) must be > 0, "
        "resolve_chi2 (%g) >= 0",
        accept_chi2, quarantine_chi2, resolve_chi2));
  }
  if (!(variance_factor_prior > 0.0) || !(min_variance_factor > 0.0) ||
      min_variance_factor > variance_factor_prior || !(variance_factor_prior_dof > 0.0)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("IncrementalLoopGateOptions: need 0 < min_variance_factor (%g) <= "
                        "variance_factor_prior (%g) and variance_factor_prior_dof (%g) > 0",
                        min_variance_factor, variance_factor_prior, variance_factor_prior_dof));
  }
  if (!(full_resolve_growth > 1.0) || resolve_window_margin < 0) {
    return absl::InvalidArgumentError(
        absl::StrFormat("IncrementalLoopGateOptions: full_resolve_growth (%g) must be > 1 and "
                        "resolve_window_margin (%d) >= 0",
                        full_resolve_growth, resolve_window_margin));
  }
  if (resolve_max_iterations < 1 || max_search_nodes < 1) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "IncrementalLoopGateOptions: resolve_max_iterations (%d) and max_search_nodes (%d) "
        "must be >= 1",
        resolve_max_iterations, max_search_nodes));
  }
  return absl::OkStatus();
}

absl::StatusOr<IncrementalLoopGateResult> GateLoopsIncrementally(
    const Se2Problem& problem, const IncrementalLoopGateOptions& options,
    const std::vector<bool>* candidates) {
  if (candidates != nullptr && candidates->size() != problem.edges.size()) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "GateLoopsIncrementally: candidates has %d entries for %d edges",
        static_cast<int>(candidates->size()), static_cast<int>(problem.edges.size())));
  }
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  if (absl::Status s = problem.Validate(); !s.ok()) return s;
  IncrementalLoopGateResult result;
  result.keep.assign(problem.edges.size(), true);
  if (problem.num_nodes() == 0) return result;

  std::vector<int> loops;
  for (size_t k = 0; k < problem.edges.size(); ++k) {
    if (!IsOdometryEdge(problem.edges[k])) loops.push_back(static_cast<int>(k));
  }
  auto newer = [&](int k) {
    return std::max(problem.edges[k].from.value(), problem.edges[k].to.value());
  };
  std::stable_sort(loops.begin(), loops.end(), [&](int a, int b) { return newer(a) < newer(b); });

  Walk walk(problem, options);
  std::vector<IncrementalLoopDecision> decisions(problem.edges.size());
  std::vector<int> accepted;  // Edge indices, in acceptance order.
  int last_full_newest = 0;   // Newest node of the last full re-solve.
  for (int k : loops) {
    const Se2Edge& edge = problem.edges[k];
    const int newest = static_cast<int>(newer(k));
    if (candidates != nullptr && !(*candidates)[k]) {
      decisions[k].edge = k;
      result.keep[k] = false;
      continue;
    }
    decisions[k].tested = true;
    walk.EnsureChained(newest);
    const std::vector<Pose2>& x = walk.estimate();
    const Eigen::Vector3d e = Se2EdgeError(edge, x[edge.from.value()], x[edge.to.value()]);
    IncrementalLoopDecision& d = decisions[k];
    d.edge = k;
    const double scale = walk.variance_factor();
    d.own_chi2 = e.dot(edge.information * e);
    d.chi2 = d.own_chi2 / scale;
    if (d.chi2 >= options.accept_chi2) {
      const Eigen::Matrix3d loop_cov = edge.information.inverse();
      const int f = static_cast<int>(edge.from.value()), t = static_cast<int>(edge.to.value());
      auto path_rejects = [&](const Eigen::Matrix3d& path_cov) {
        d.chi2 = e.dot((loop_cov + path_cov).inverse() * e) / scale;
        return d.chi2 >= options.accept_chi2;
      };
      // The odometry chain is one of the paths the search weighs, and the
      // most uncertain one a connected graph offers, so a loop failing with
      // its covariance fails with the least-uncertain path too (exactly when
      // the path's covariance is below the chain's in the PSD order; the
      // search minimises translation variance, close to that). A nearby
      // remembered path is tried next (Walk::RejectedByNearbyPath).
      if (path_rejects(walk.ChainCovariance(f, t))) {
        ++result.chain_rejected;
      } else if (walk.RejectedByNearbyPath(f, t, path_rejects)) {
        ++result.nearby_path_rejected;
      } else {
        ++result.searches;
        path_rejects(walk.PathCovariance(f, t, newest));
      }
    }
    if (d.chi2 >= options.accept_chi2) {
      result.keep[k] = false;
      continue;
    }
    walk.AddLoop(k);
    d.accepted = true;
    if (d.own_chi2 < options.resolve_chi2) {
      accepted.push_back(k);
      continue;
    }
    // A correcting loop: re-solve, and convict it if it breaks earlier ones.
    // A full re-solve each time the solved graph has doubled (O(log n) of
    // them) re-optimises the old map and measures sigma0^2; in between, only
    // the nodes since the trajectory was last tied to the map move. None
    // after the first once the graph cannot double again before the walk
    // ends: the caller's final solve re-optimises everything anyway (M3500:
    // the last one, at node 3192 of 3500, was a third of the walk's time).
    int oldest_free = 0;
    const bool doubled = newest >= options.full_resolve_growth * last_full_newest;
    const bool can_double_again =
        last_full_newest == 0 || newest * options.full_resolve_growth <= problem.num_nodes();
    const bool full = !options.windowed_resolves || (doubled && can_double_again);
    if (full) {
      last_full_newest = newest;
      ++result.full_resolves;
    } else {
      oldest_free = static_cast<int>(std::min(edge.from.value(), edge.to.value()));
      if (!accepted.empty()) {
        const int tied = static_cast<int>(newer(accepted.back())) - options.resolve_window_margin;
        oldest_free = std::max(oldest_free, std::min(tied, newest - 1));
      }
    }
    // Only loops with a free node can change.
    std::vector<int> moved;
    std::vector<double> before;
    for (int a : accepted) {
      if (static_cast<int>(newer(a)) < oldest_free) continue;
      moved.push_back(a);
      before.push_back(Se2EdgeChi2(problem.edges[a], walk.estimate()));
    }
    Walk::Saved snapshot = walk.Snapshot();
    if (absl::Status s = walk.Resolve(newest, oldest_free, /*update_variance_factor=*/full);
        !s.ok()) {
      return s;
    }
    bool breaks = false;
    for (size_t a = 0; a < moved.size() && !breaks; ++a) {
      const double after = Se2EdgeChi2(problem.edges[moved[a]], walk.estimate());
      breaks = after >= options.quarantine_chi2 && before[a] < options.quarantine_chi2;
    }
    if (breaks) {
      walk.RemoveLoop(k);
      walk.Restore(std::move(snapshot));
      d.accepted = false;
      d.burst_rejected = true;
      result.keep[k] = false;
      ++result.bursts_rejected;
      continue;
    }
    accepted.push_back(k);
  }
  result.resolves = walk.resolves();
  result.freed_nodes = walk.freed_nodes();
  result.variance_factor = walk.variance_factor();
  walk.EnsureChained(problem.num_nodes() - 1);
  result.poses = walk.estimate();
  for (int k : loops) result.decisions.push_back(decisions[k]);
  std::sort(result.decisions.begin(), result.decisions.end(),
            [](const IncrementalLoopDecision& a, const IncrementalLoopDecision& b) {
              return a.edge < b.edge;
            });
  return result;
}

struct PathChi2Tester::State {
  State(const Se2Problem& p, const IncrementalLoopGateOptions& o)
      : problem(p), options(o), walk(p, options) {}
  const Se2Problem& problem;
  const IncrementalLoopGateOptions options;
  Walk walk;
};

PathChi2Tester::PathChi2Tester(const Se2Problem& problem, const IncrementalLoopGateOptions& options)
    : state_(std::make_unique<State>(problem, options)) {}

PathChi2Tester::~PathChi2Tester() = default;

absl::StatusOr<std::vector<double>> PathChi2Tester::Chi2(const std::vector<bool>& keep,
                                                         const std::vector<Pose2>& poses,
                                                         double variance_factor,
                                                         const std::vector<int>& edges) {
  const Se2Problem& problem = state_->problem;
  if (absl::Status s = state_->options.Validate(); !s.ok()) return s;
  if (keep.size() != problem.edges.size() || poses.size() != problem.poses.size() ||
      !(variance_factor > 0.0)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "PathChi2AtSolution: keep (%d) must match edges (%d), poses (%d) nodes (%d), and "
        "variance_factor (%g) be > 0",
        static_cast<int>(keep.size()), static_cast<int>(problem.edges.size()),
        static_cast<int>(poses.size()), problem.num_nodes(), variance_factor));
  }
  Walk& walk = state_->walk;
  walk.SetEstimate(poses);
  walk.ClearAdjacency();
  for (size_t k = 0; k < problem.edges.size(); ++k) {
    if (keep[k] && !IsOdometryEdge(problem.edges[k])) walk.AddAdjacency(static_cast<int>(k));
  }
  std::vector<double> chi2;
  chi2.reserve(edges.size());
  for (int k : edges) {
    if (k < 0 || k >= static_cast<int>(problem.edges.size()) || keep[k]) {
      return absl::InvalidArgumentError(
          absl::StrFormat("PathChi2AtSolution: edge %d is out of range or kept", k));
    }
    const Se2Edge& edge = problem.edges[k];
    const Eigen::Vector3d e = Se2EdgeError(edge, poses[edge.from.value()], poses[edge.to.value()]);
    const Eigen::Matrix3d S =
        edge.information.inverse() + walk.PathCovariance(static_cast<int>(edge.from.value()),
                                                         static_cast<int>(edge.to.value()),
                                                         problem.num_nodes() - 1);
    chi2.push_back(e.dot(S.inverse() * e) / variance_factor);
  }
  return chi2;
}

absl::StatusOr<std::vector<double>> PathChi2AtSolution(const Se2Problem& problem,
                                                       const std::vector<bool>& keep,
                                                       const std::vector<Pose2>& poses,
                                                       double variance_factor,
                                                       const std::vector<int>& edges,
                                                       const IncrementalLoopGateOptions& options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  return PathChi2Tester(problem, options).Chi2(keep, poses, variance_factor, edges);
}

}  // namespace loopmap
