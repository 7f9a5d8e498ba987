// Se2BayesTree: the eliminated form of a linearized SE(2) pose graph, kept so
// that an update re-eliminates only the part of the graph it touches (iSAM2's
// Bayes tree; Kaess et al. 2012).
//
// Every clique holds one variable (three degrees of freedom): an elimination
// tree, which is a valid Bayes tree with singleton cliques. Eliminating a
// variable f gathers every factor whose earliest-eliminated variable is f into
// a dense Hessian over f and its separator S and keeps
//   - the conditional  H_ff d_f = -(g_f + H_fS d_S), with H_ff's Cholesky, and
//   - the marginal     the Schur complement on S, cached so that the clique's
//                      subtree can be reattached without being re-eliminated.
// The clique's parent is the earliest-eliminated variable of S; all of S are
// ancestors.
//
// Removing the cliques of some variables and all their ancestors (the "top")
// leaves orphan subtrees whose marginals depend only on factors and
// linearization points inside them; the caller re-eliminates the top's own
// factors together with those marginals. Back-substitution runs from the roots
// and descends only where something changed (iSAM2's wildfire).
//
// Variables are dense ints [0, num_variables()); a variable that was never
// eliminated is simply not in the tree. Not thread-safe; distinct instances
// are independent.
#ifndef LOOPMAP_CORE_GRAPH_OPTIMIZER_SE2_BAYES_TREE_H_
#define LOOPMAP_CORE_GRAPH_OPTIMIZER_SE2_BAYES_TREE_H_

#include <vector>

#include "Eigen/Cholesky"
#include "Eigen/Core"
#include "absl/status/status.h"
#include "core/graph/optimizer/hessian_factor.h"

namespace loopmap {

class Se2BayesTree {
 public:
  static constexpr int kNoParent = -1;

  // Makes room for variables [0, num_variables); never shrinks.
  void Grow(int num_variables);
  int num_variables() const { return static_cast<int>(cliques_.size()); }

  bool Contains(int var) const { return cliques_[static_cast<size_t>(var)].eliminated; }
  // kNoParent for a root or a variable not in the tree.
  int Parent(int var) const { return cliques_[static_cast<size_t>(var)].parent; }
  const std::vector<int>& Separator(int var) const {
    return cliques_[static_cast<size_t>(var)].marginal.keys;
  }
  // The Schur complement var's subtree leaves on its separator.
  const HessianFactor& Marginal(int var) const {
    return cliques_[static_cast<size_t>(var)].marginal;
  }

  // Removes the cliques of `vars` and of all their ancestors. `top` receives
  // every removed variable and every variable of `vars` not in the tree (each
  // once); `orphans` the cliques left without a parent. Orphans keep their
  // conditionals and marginals until Eliminate reattaches them.
  void RemoveTop(const std::vector<int>& vars, std::vector<int>* top, std::vector<int>* orphans);

  // Eliminates `factors` in `ordering`, which must list every variable the
  // factors name (and every one of them must be out of the tree), and
  // reattaches each orphan below the earliest-eliminated variable of its
  // separator. The factors are read, not kept. INTERNAL if a variable has no
  // factor or a non-positive-definite Hessian (the tree is then unusable).
  absl::Status Eliminate(const std::vector<int>& ordering,
                         const std::vector<const HessianFactor*>& factors,
                         const std::vector<int>& orphans);

  // Back-substitutes into `delta` (num_variables() long) from the roots down.
  // A clique is solved when it was eliminated since the last Solve or when a
  // separator variable changed by more than `wildfire_threshold` (max-abs);
  // the descent stops below cliques that were not solved. 0 is exact. Returns
  // how many cliques were solved.
  int Solve(double wildfire_threshold, std::vector<Eigen::Vector3d>* delta);

 private:
  struct Clique {
    bool eliminated = false;
    bool replaced = false;  // Eliminated since the last Solve.
    int parent = kNoParent;
    std::vector<int> children;
    Eigen::LLT<Eigen::Matrix3d> llt_ff;  // Of H_ff.
    Eigen::MatrixXd H_fS;                // 3 x 3 |S|, columns in marginal.keys order.
    Eigen::Vector3d g_f = Eigen::Vector3d::Zero();
    HessianFactor marginal;  // Over S (marginal.keys); empty at a root.
  };

  std::vector<Clique> cliques_;
  std::vector<int> roots_;
  // Scratch, one entry per variable, kept between calls to avoid clearing.
  std::vector<int> position_;       // Elimination position during Eliminate, else -1.
  std::vector<int> local_;          // Block index while a clique is assembled, else -1.
  std::vector<int> top_stamp_;      // == stamp_ when removed by the current RemoveTop.
  std::vector<int> changed_stamp_;  // == stamp_ when changed in the current Solve.
  int stamp_ = 0;
};

}  // namespace loopmap

#endif  // LOOPMAP_CORE_GRAPH_OPTIMIZER_SE2_BAYES_TREE_H_
