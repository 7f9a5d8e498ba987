// Se2BayesTree: the eliminated form of a linearized SE(2) pose graph, kept so
// that an update re-eliminates only the part of the graph it touches (iSAM2's
// Bayes tree; Kaess et al. 2012).
//
// A clique holds one or more frontal variables F (three degrees of freedom
// each) and a separator S, all of S eliminated later and all in ancestor
// cliques. Eliminating F gathers every factor whose earliest-eliminated
// variable lies in F into one dense Hessian over F and S and keeps
//   - the conditional  d_F = b_F - A_FS d_S with A_FS = H_FF^-1 H_FS and
//                      b_F = -H_FF^-1 g_F, so back-substitution is one
//                      matrix-vector product per clique, and
//   - the marginal     the Schur complement on S, cached so that the clique's
//                      subtree can be reattached without being re-eliminated.
// The parent is the clique of S's earliest-eliminated variable. Consecutive
// variables of the order share a clique when the next one's front would be
// exactly this one's minus the variables already eliminated (a fundamental
// supernode): one dense factorisation instead of a chain of copies of nearly
// the same separator.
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

#include <memory>
#include <vector>

#include "Eigen/Cholesky"
#include "Eigen/Core"
#include "absl/status/status.h"
#include "core/graph/optimizer/hessian_factor.h"

namespace loopmap {

class Se2BayesTree {
 public:
  static constexpr int kNone = -1;

  // Makes room for variables [0, num_variables); never shrinks.
  void Grow(int num_variables);
  int num_variables() const { return static_cast<int>(var_clique_.size()); }

  bool Contains(int var) const { return var_clique_[static_cast<size_t>(var)] != kNone; }
  int num_cliques() const { return static_cast<int>(cliques_.size() - free_cliques_.size()); }
  // The Schur complement the subtree of `clique` (an id from RemoveTop's
  // orphans) leaves on its separator, whose variables are its keys.
  const HessianFactor& Marginal(int clique) const {
    return cliques_[static_cast<size_t>(clique)]->marginal;
  }

  // Removes the cliques of `vars` and of all their ancestors. `top` receives
  // every variable of a removed clique and every variable of `vars` not in the
  // tree (each once); `orphans` the ids of the cliques left without a parent.
  // Orphans keep their conditionals and marginals until Eliminate reattaches
  // them.
  void RemoveTop(const std::vector<int>& vars, std::vector<int>* top, std::vector<int>* orphans);

  // Budgeting an update before RemoveTop: how many variables RemoveTop of
  // `vars` together with everything marked since ClearMarks would remove
  // beyond what is marked already (variables not in the tree count one each).
  // With `commit` the result is marked.
  int MarkTop(const std::vector<int>& vars, bool commit);
  void ClearMarks() { ++mark_epoch_; }

  // Eliminates `factors` in `ordering`, which must list every variable the
  // factors name (and every one of them must be out of the tree), and
  // reattaches each orphan below the clique of the earliest-eliminated
  // variable of its separator. The factors are read, not kept. INTERNAL if a
  // variable has no factor or a non-positive-definite Hessian (the tree is
  // then unusable).
  absl::Status Eliminate(const std::vector<int>& ordering,
                         const std::vector<const HessianFactor*>& factors,
                         const std::vector<int>& orphans);

  // Back-substitutes into `delta` (num_variables() long) from the roots down.
  // A clique is solved when it was eliminated since the last Solve or when a
  // separator variable changed by more than `wildfire_threshold` (max-abs) in
  // this Solve; the descent stops below cliques that were not solved. 0 is
  // exact. Returns how many variables were solved.
  int Solve(double wildfire_threshold, std::vector<Eigen::Vector3d>* delta);

 private:
  struct Clique {
    std::vector<int> frontals;  // In elimination order.
    int parent = kNone;
    bool replaced = false;  // Eliminated since the last Solve.
    std::vector<int> children;
    Eigen::MatrixXd A_FS;    // H_FF^-1 H_FS, columns in marginal.keys order.
    Eigen::VectorXd b_F;     // -H_FF^-1 g_F.
    HessianFactor marginal;  // Over S = marginal.keys; empty at a root.
  };

  int NewClique();

  // unique_ptr: marginals are referenced by address while others are added.
  std::vector<std::unique_ptr<Clique>> cliques_;
  std::vector<int> free_cliques_;
  std::vector<int> var_clique_;  // Per variable, kNone when not in the tree.
  std::vector<int> roots_;
  // Scratch kept between calls to avoid clearing.
  std::vector<int> position_;       // Per variable: position during Eliminate, else -1.
  std::vector<int> local_;          // Per variable: block in the front being built, else -1.
  std::vector<int> top_stamp_;      // Per variable: == stamp_ when put in `top`.
  std::vector<int> clique_stamp_;   // Per clique: == stamp_ when removed by RemoveTop.
  std::vector<int> changed_stamp_;  // Per variable: == stamp_ when changed in Solve.
  int stamp_ = 0;
  // MarkTop's committed and trial marks, per variable (for those not in the
  // tree) and per clique.
  std::vector<int> var_mark_, var_trial_, clique_mark_, clique_trial_;
  std::vector<int> trial_vars_, trial_cliques_;
  int mark_epoch_ = 1, trial_epoch_ = 0;
};

}  // namespace loopmap

#endif  // LOOPMAP_CORE_GRAPH_OPTIMIZER_SE2_BAYES_TREE_H_
