// PathCovarianceSearch: the covariance of the relative pose X_f^-1 X_t of
// two nodes of a 2-D pose graph, propagated to first order along the
// least-uncertain path between them over the graph's odometry and the loops
// added to it (Olson's Dijkstra projection), at an estimate its owner keeps
// and announces changes of (Changed). Also the odometry chain's covariance in
// O(1) (prefix sums: the most uncertain path a connected graph offers) and
// the paths of the last searches, which bound a nearby loop's covariance
// without a search of its own. Used by the incremental loop gate's walk and
// by PathChi2Tester (incremental_loop_gate.h).
//
// First-order propagation along a path, Sigma_next = A Sigma_k A^T + C' with
// A = Ad(X_next^-1 X_k), is a plain sum in world perturbations:
// W = Ad(X) Sigma Ad(X)^T grows by Ad(X_b) C_e Ad(X_b)^T per edge e = a -> b
// (its covariance C_e is in b's frame), whichever way it is walked. The
// search therefore adds cached 3x3 matrices and needs no trigonometry.
//
// Thread-safety: none; one owner.
#ifndef LOOPMAP_CORE_GRAPH_OPTIMIZER_PATH_COVARIANCE_SEARCH_H_
#define LOOPMAP_CORE_GRAPH_OPTIMIZER_PATH_COVARIANCE_SEARCH_H_

#include <algorithm>
#include <array>
#include <cstdlib>
#include <vector>

#include "Eigen/Core"
#include "core/graph/optimizer/indexed_frontier.h"
#include "core/graph/optimizer/se2_problem.h"

namespace loopmap {

class PathCovarianceSearch {
 public:
  // `problem` and `estimate` (one pose per node, the owner's) must outlive
  // it. A search settles at most `max_search_nodes` nodes before it falls
  // back to the odometry chain.
  PathCovarianceSearch(const Se2Problem& problem, const std::vector<Pose2>& estimate,
                       int max_search_nodes);

  // Edge index of the odometry edge (k-1 -> k), or -1.
  int odometry_into(int k) const { return odometry_into_[k]; }
  // The loops added so far that touch `node`.
  const std::vector<int>& loops_at(int node) const { return adjacency_[node]; }

  // The loops a path may cross (odometry always may).
  void AddLoop(int edge_index);
  void RemoveLoop(int edge_index);
  void ClearLoops();

  // The estimate of nodes >= from changed (every change is a suffix: a
  // re-solve frees [oldest_free, newest] and re-chains what follows), so the
  // caches of the prefix before it stay valid.
  void Changed(int from);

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
  Eigen::Matrix3d PathCovariance(int f, int t, int newest);

  // Covariance of X_f^-1 X_t along the odometry chain, in O(1): prefix sums
  // of the world-frame step covariances (see PathCovariance) at the current
  // estimate, extended only as far as asked (a re-solve changes the whole
  // suffix from its window on, and the walk asks only up to its newest node:
  // rebuilding to the end after each of ~70 re-solves was ~10 % of the walk
  // on M3500).
  Eigen::Matrix3d ChainCovariance(int f, int t);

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

 private:
  // The world-frame covariance of the search's path from f to t, summed
  // from f as the search added it.
  Eigen::Matrix3d PathW(int f, int t);
  // World-frame covariance of the odometry chain between a and b (prefix
  // sums, see ChainCovariance); false when no chain joins them.
  bool ChainW(int a, int b, Eigen::Matrix3d* W);
  // Keeps the path the search just found (path_) in place of the oldest.
  void Remember(int f, int t);
  // Ad(X_b) C_e Ad(X_b)^T for edge e = a -> b at the current estimate.
  const Eigen::Matrix3d& WorldCovariance(int edge_index);
  // A world-frame covariance W expressed in node t's frame.
  Eigen::Matrix3d InFrameOf(int t, const Eigen::Matrix3d& W) const;

  const Se2Problem& problem_;
  const std::vector<Pose2>& estimate_;
  const int max_search_nodes_;
  std::vector<int> odometry_into_;  // Edge index of (k-1 -> k), or -1.
  std::vector<int> segment_;        // Odometry-connected run of each node.
  std::vector<Eigen::Matrix3d> covariance_;
  std::vector<std::vector<int>> adjacency_;  // Added loops per node.
  // Per edge: a search may cross it (odometry into a node, added loops).
  std::vector<char> in_graph_;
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

}  // namespace loopmap

#endif  // LOOPMAP_CORE_GRAPH_OPTIMIZER_PATH_COVARIANCE_SEARCH_H_
