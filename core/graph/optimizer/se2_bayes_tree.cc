#include "core/graph/optimizer/se2_bayes_tree.h"

#include <algorithm>

#include "absl/strings/str_format.h"

namespace loopmap {

void Se2BayesTree::Grow(int num_variables) {
  const size_t n = static_cast<size_t>(num_variables);
  if (n <= var_clique_.size()) return;
  var_clique_.resize(n, kNone);
  position_.resize(n, -1);
  local_.resize(n, -1);
  top_stamp_.resize(n, 0);
  changed_stamp_.resize(n, 0);
  var_mark_.resize(n, 0);
  var_trial_.resize(n, 0);
}

int Se2BayesTree::NewClique() {
  if (!free_cliques_.empty()) {
    const int id = free_cliques_.back();
    free_cliques_.pop_back();
    return id;
  }
  cliques_.push_back(std::make_unique<Clique>());
  clique_stamp_.push_back(0);
  clique_mark_.push_back(0);
  clique_trial_.push_back(0);
  return static_cast<int>(cliques_.size()) - 1;
}

void Se2BayesTree::RemoveTop(const std::vector<int>& vars, std::vector<int>* top,
                             std::vector<int>* orphans) {
  ++stamp_;
  std::vector<int> removed;
  for (int v : vars) {
    if (var_clique_[static_cast<size_t>(v)] == kNone) {
      if (top_stamp_[static_cast<size_t>(v)] != stamp_) {
        top_stamp_[static_cast<size_t>(v)] = stamp_;
        top->push_back(v);
      }
      continue;
    }
    for (int c = var_clique_[static_cast<size_t>(v)];
         c != kNone && clique_stamp_[static_cast<size_t>(c)] != stamp_;
         c = cliques_[static_cast<size_t>(c)]->parent) {
      clique_stamp_[static_cast<size_t>(c)] = stamp_;
      removed.push_back(c);
    }
  }
  std::erase_if(roots_, [&](int r) { return clique_stamp_[static_cast<size_t>(r)] == stamp_; });
  for (int id : removed) {
    Clique& c = *cliques_[static_cast<size_t>(id)];
    for (int f : c.frontals) {
      top->push_back(f);
      var_clique_[static_cast<size_t>(f)] = kNone;
    }
    for (int child : c.children) {
      if (clique_stamp_[static_cast<size_t>(child)] != stamp_) {
        orphans->push_back(child);
        cliques_[static_cast<size_t>(child)]->parent = kNone;
      }
    }
    c.frontals.clear();
    c.children.clear();
    c.parent = kNone;
    free_cliques_.push_back(id);
  }
}

int Se2BayesTree::MarkTop(const std::vector<int>& vars, bool commit) {
  ++trial_epoch_;
  trial_vars_.clear();
  trial_cliques_.clear();
  int added = 0;
  for (int v : vars) {
    int c = var_clique_[static_cast<size_t>(v)];
    if (c == kNone) {
      if (var_mark_[static_cast<size_t>(v)] != mark_epoch_ &&
          var_trial_[static_cast<size_t>(v)] != trial_epoch_) {
        var_trial_[static_cast<size_t>(v)] = trial_epoch_;
        trial_vars_.push_back(v);
        ++added;
      }
      continue;
    }
    for (; c != kNone && clique_mark_[static_cast<size_t>(c)] != mark_epoch_ &&
           clique_trial_[static_cast<size_t>(c)] != trial_epoch_;
         c = cliques_[static_cast<size_t>(c)]->parent) {
      clique_trial_[static_cast<size_t>(c)] = trial_epoch_;
      trial_cliques_.push_back(c);
      added += static_cast<int>(cliques_[static_cast<size_t>(c)]->frontals.size());
    }
  }
  if (commit) {
    for (int v : trial_vars_) var_mark_[static_cast<size_t>(v)] = mark_epoch_;
    for (int c : trial_cliques_) clique_mark_[static_cast<size_t>(c)] = mark_epoch_;
  }
  return added;
}

absl::Status Se2BayesTree::Eliminate(const std::vector<int>& ordering,
                                     const std::vector<const HessianFactor*>& factors,
                                     const std::vector<int>& orphans) {
  const size_t n = ordering.size();
  for (size_t k = 0; k < n; ++k) position_[static_cast<size_t>(ordering[k])] = static_cast<int>(k);
  auto position = [&](int var) { return position_[static_cast<size_t>(var)]; };
  // Each factor waits at its earliest-eliminated variable.
  std::vector<std::vector<const HessianFactor*>> waiting(n);
  for (const HessianFactor* f : factors) {
    const int first = *std::min_element(f->keys.begin(), f->keys.end(),
                                        [&](int a, int b) { return position(a) < position(b); });
    waiting[static_cast<size_t>(position(first))].push_back(f);
  }
  auto in_front = [&](const HessianFactor* f) {
    return std::all_of(f->keys.begin(), f->keys.end(),
                       [&](int key) { return local_[static_cast<size_t>(key)] >= 0; });
  };
  absl::Status status;
  std::vector<int> keys, created;
  for (size_t k = 0; k < n;) {
    keys.clear();
    for (const HessianFactor* f : waiting[k]) {
      for (int key : f->keys) {
        if (local_[static_cast<size_t>(key)] < 0) {
          local_[static_cast<size_t>(key)] = 0;
          keys.push_back(key);
        }
      }
    }
    std::sort(keys.begin(), keys.end(), [&](int a, int b) { return position(a) < position(b); });
    if (keys.empty() || keys[0] != ordering[k]) {
      for (int key : keys) local_[static_cast<size_t>(key)] = -1;
      status = absl::InternalError(
          absl::StrFormat("variable %d has no factor to eliminate", ordering[k]));
      break;
    }
    // The next variables of the order join this clique while their fronts
    // add nothing: their waiting factors (complete by now, since every
    // earlier variable is eliminated) lie inside this front.
    size_t nf = 1;
    while (k + nf < n && nf < keys.size() && keys[nf] == ordering[k + nf] &&
           std::all_of(waiting[k + nf].begin(), waiting[k + nf].end(), in_front)) {
      ++nf;
    }
    for (size_t b = 0; b < keys.size(); ++b) {
      local_[static_cast<size_t>(keys[b])] = static_cast<int>(b);
    }
    const int dim = 3 * static_cast<int>(keys.size());
    const int d_F = 3 * static_cast<int>(nf);
    const int s = dim - d_F;
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(dim, dim);
    Eigen::VectorXd g = Eigen::VectorXd::Zero(dim);
    for (size_t j = k; j < k + nf; ++j) {
      for (const HessianFactor* f : waiting[j]) {
        for (size_t a = 0; a < f->keys.size(); ++a) {
          const int la = 3 * local_[static_cast<size_t>(f->keys[a])];
          const int fa = 3 * static_cast<int>(a);
          g.segment<3>(la) += f->g.segment<3>(fa);
          for (size_t b = 0; b < f->keys.size(); ++b) {
            // Lower triangle only; the Cholesky and the Schur complement read no more.
            const int lb = 3 * local_[static_cast<size_t>(f->keys[b])];
            if (lb <= la) H.block<3, 3>(la, lb) += f->H.block<3, 3>(fa, 3 * static_cast<int>(b));
          }
        }
      }
    }
    for (int key : keys) local_[static_cast<size_t>(key)] = -1;
    const int id = NewClique();
    Clique& c = *cliques_[static_cast<size_t>(id)];
    const Eigen::LLT<Eigen::MatrixXd> llt_FF(H.topLeftCorner(d_F, d_F));  // Reads the lower half.
    if (llt_FF.info() != Eigen::Success) {
      status = absl::InternalError(absl::StrFormat(
          "variables %d.. have a Hessian that is not positive definite", ordering[k]));
      break;
    }
    c.frontals.assign(keys.begin(), keys.begin() + static_cast<std::ptrdiff_t>(nf));
    for (int f : c.frontals) var_clique_[static_cast<size_t>(f)] = id;
    c.marginal.keys.assign(keys.begin() + static_cast<std::ptrdiff_t>(nf), keys.end());
    c.replaced = true;
    c.parent = kNone;
    created.push_back(id);
    // With L L^T = H_FF: W = L^-1 H_FS, w = L^-1 g_F; the marginal is
    // H_SS - W^T W, g_S - W^T w, and the conditional A_FS = L^-T W,
    // b_F = -L^-T w.
    Eigen::VectorXd w = g.head(d_F);
    llt_FF.matrixL().solveInPlace(w);
    if (s > 0) {
      Eigen::MatrixXd W = H.bottomLeftCorner(s, d_F).transpose();
      llt_FF.matrixL().solveInPlace(W);
      c.marginal.H = H.bottomRightCorner(s, s);
      c.marginal.H.selfadjointView<Eigen::Lower>().rankUpdate(W.transpose(), -1.0);
      c.marginal.H.triangularView<Eigen::StrictlyUpper>() = c.marginal.H.transpose();
      c.marginal.g = g.tail(s);
      c.marginal.g.noalias() -= W.transpose() * w;
      llt_FF.matrixU().solveInPlace(W);
      c.A_FS = std::move(W);
      waiting[static_cast<size_t>(position(c.marginal.keys[0]))].push_back(&c.marginal);
    } else {
      c.A_FS.resize(d_F, 0);
      c.marginal.H.resize(0, 0);
      c.marginal.g.resize(0);
    }
    llt_FF.matrixU().solveInPlace(w);
    c.b_F = -w;
    k += nf;
  }
  if (status.ok()) {
    for (const std::vector<int>* ids : {static_cast<const std::vector<int>*>(&created), &orphans}) {
      for (int id : *ids) {
        Clique& c = *cliques_[static_cast<size_t>(id)];
        if (c.marginal.keys.empty()) {
          roots_.push_back(id);
          continue;
        }
        const int first =
            *std::min_element(c.marginal.keys.begin(), c.marginal.keys.end(),
                              [&](int a, int b) { return position(a) < position(b); });
        c.parent = var_clique_[static_cast<size_t>(first)];
        cliques_[static_cast<size_t>(c.parent)]->children.push_back(id);
      }
    }
  }
  for (int v : ordering) position_[static_cast<size_t>(v)] = -1;
  return status;
}

int Se2BayesTree::Solve(double wildfire_threshold, std::vector<Eigen::Vector3d>* delta) {
  ++stamp_;
  int solved = 0;
  std::vector<int> stack(roots_.begin(), roots_.end());
  Eigen::VectorXd d_S, rhs;
  while (!stack.empty()) {
    Clique& c = *cliques_[static_cast<size_t>(stack.back())];
    stack.pop_back();
    const std::vector<int>& separator = c.marginal.keys;
    bool dirty = c.replaced;
    for (size_t k = 0; k < separator.size() && !dirty; ++k) {
      dirty = changed_stamp_[static_cast<size_t>(separator[k])] == stamp_;
    }
    if (!dirty) continue;
    c.replaced = false;
    d_S.resize(3 * static_cast<int>(separator.size()));
    for (size_t k = 0; k < separator.size(); ++k) {
      d_S.segment<3>(3 * static_cast<int>(k)) = (*delta)[static_cast<size_t>(separator[k])];
    }
    rhs = c.b_F;
    if (!separator.empty()) rhs.noalias() -= c.A_FS * d_S;
    for (size_t k = 0; k < c.frontals.size(); ++k) {
      const Eigen::Vector3d d_f = rhs.segment<3>(3 * static_cast<int>(k));
      Eigen::Vector3d& d_old = (*delta)[static_cast<size_t>(c.frontals[k])];
      if ((d_f - d_old).cwiseAbs().maxCoeff() > wildfire_threshold) {
        changed_stamp_[static_cast<size_t>(c.frontals[k])] = stamp_;
      }
      d_old = d_f;
    }
    solved += static_cast<int>(c.frontals.size());
    stack.insert(stack.end(), c.children.begin(), c.children.end());
  }
  return solved;
}

}  // namespace loopmap
