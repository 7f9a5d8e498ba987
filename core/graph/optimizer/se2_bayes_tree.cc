#include "core/graph/optimizer/se2_bayes_tree.h"

#include <algorithm>

#include "absl/strings/str_format.h"

namespace loopmap {

void Se2BayesTree::Grow(int num_variables) {
  const size_t n = static_cast<size_t>(num_variables);
  if (n <= cliques_.size()) return;
  cliques_.resize(n);
  position_.resize(n, -1);
  local_.resize(n, -1);
  top_stamp_.resize(n, 0);
  changed_stamp_.resize(n, 0);
}

void Se2BayesTree::RemoveTop(const std::vector<int>& vars, std::vector<int>* top,
                             std::vector<int>* orphans) {
  ++stamp_;
  const size_t first = top->size();
  for (int v : vars) {
    for (int u = v; u != kNoParent && top_stamp_[static_cast<size_t>(u)] != stamp_;) {
      top_stamp_[static_cast<size_t>(u)] = stamp_;
      top->push_back(u);
      const Clique& c = cliques_[static_cast<size_t>(u)];
      u = c.eliminated ? c.parent : kNoParent;
    }
  }
  for (size_t k = first; k < top->size(); ++k) {
    Clique& c = cliques_[static_cast<size_t>((*top)[k])];
    for (int child : c.children) {
      if (top_stamp_[static_cast<size_t>(child)] != stamp_) {
        orphans->push_back(child);
        cliques_[static_cast<size_t>(child)].parent = kNoParent;
      }
    }
    c.children.clear();
    c.eliminated = false;
    c.parent = kNoParent;
  }
  std::erase_if(roots_, [&](int r) { return top_stamp_[static_cast<size_t>(r)] == stamp_; });
}

absl::Status Se2BayesTree::Eliminate(const std::vector<int>& ordering,
                                     const std::vector<const HessianFactor*>& factors,
                                     const std::vector<int>& orphans) {
  for (size_t k = 0; k < ordering.size(); ++k) {
    position_[static_cast<size_t>(ordering[k])] = static_cast<int>(k);
  }
  auto position = [&](int var) { return position_[static_cast<size_t>(var)]; };
  auto earliest = [&](const std::vector<int>& keys) {
    return *std::min_element(keys.begin(), keys.end(),
                             [&](int a, int b) { return position(a) < position(b); });
  };
  // Each factor waits at its earliest-eliminated variable.
  std::vector<std::vector<const HessianFactor*>> waiting(ordering.size());
  for (const HessianFactor* f : factors) {
    waiting[static_cast<size_t>(position(earliest(f->keys)))].push_back(f);
  }
  absl::Status status;
  std::vector<int> keys;
  for (size_t k = 0; k < ordering.size() && status.ok(); ++k) {
    const int f_var = ordering[k];
    Clique& c = cliques_[static_cast<size_t>(f_var)];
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
    for (size_t b = 0; b < keys.size(); ++b)
      local_[static_cast<size_t>(keys[b])] = static_cast<int>(b);
    if (keys.empty() || keys[0] != f_var) {
      status =
          absl::InternalError(absl::StrFormat("variable %d has no factor to eliminate", f_var));
      for (int key : keys) local_[static_cast<size_t>(key)] = -1;
      break;
    }
    const int dim = 3 * static_cast<int>(keys.size());
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(dim, dim);
    Eigen::VectorXd g = Eigen::VectorXd::Zero(dim);
    for (const HessianFactor* f : waiting[k]) {
      for (size_t a = 0; a < f->keys.size(); ++a) {
        const int la = 3 * local_[static_cast<size_t>(f->keys[a])];
        const int fa = 3 * static_cast<int>(a);
        g.segment<3>(la) += f->g.segment<3>(fa);
        for (size_t b = 0; b < f->keys.size(); ++b) {
          H.block<3, 3>(la, 3 * local_[static_cast<size_t>(f->keys[b])]) +=
              f->H.block<3, 3>(fa, 3 * static_cast<int>(b));
        }
      }
    }
    for (int key : keys) local_[static_cast<size_t>(key)] = -1;
    c.llt_ff.compute(H.topLeftCorner<3, 3>());
    if (c.llt_ff.info() != Eigen::Success) {
      status = absl::InternalError(
          absl::StrFormat("variable %d has a Hessian that is not positive definite", f_var));
      break;
    }
    const int s = dim - 3;
    c.H_fS = H.topRightCorner(3, s);
    c.g_f = g.head<3>();
    c.marginal.keys.assign(keys.begin() + 1, keys.end());
    c.eliminated = true;
    c.replaced = true;  // Children were attached when they were eliminated.
    if (s == 0) {
      c.parent = kNoParent;
      c.marginal.H.resize(0, 0);
      c.marginal.g.resize(0);
      roots_.push_back(f_var);
      continue;
    }
    // With L L^T = H_ff: marginal = H_SS - (L^-1 H_fS)^T (L^-1 H_fS), exactly
    // symmetric by construction.
    const Eigen::MatrixXd W = c.llt_ff.matrixL().solve(c.H_fS);
    const Eigen::Vector3d w = c.llt_ff.matrixL().solve(c.g_f);
    c.marginal.H = H.bottomRightCorner(s, s);
    c.marginal.H.noalias() -= W.transpose() * W;
    c.marginal.g = g.tail(s);
    c.marginal.g.noalias() -= W.transpose() * w;
    c.parent = keys[1];
    cliques_[static_cast<size_t>(c.parent)].children.push_back(f_var);
    waiting[static_cast<size_t>(position(c.parent))].push_back(&c.marginal);
  }
  if (status.ok()) {
    for (int o : orphans) {
      Clique& c = cliques_[static_cast<size_t>(o)];
      c.parent = earliest(c.marginal.keys);
      cliques_[static_cast<size_t>(c.parent)].children.push_back(o);
    }
  }
  for (int v : ordering) position_[static_cast<size_t>(v)] = -1;
  return status;
}

int Se2BayesTree::Solve(double wildfire_threshold, std::vector<Eigen::Vector3d>* delta) {
  ++stamp_;
  int solved = 0;
  std::vector<int> stack(roots_.begin(), roots_.end());
  Eigen::VectorXd d_S;
  while (!stack.empty()) {
    const int f_var = stack.back();
    stack.pop_back();
    Clique& c = cliques_[static_cast<size_t>(f_var)];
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
    Eigen::Vector3d rhs = -c.g_f;
    if (!separator.empty()) rhs.noalias() -= c.H_fS * d_S;
    const Eigen::Vector3d d_f = c.llt_ff.solve(rhs);
    Eigen::Vector3d& d_old = (*delta)[static_cast<size_t>(f_var)];
    if ((d_f - d_old).cwiseAbs().maxCoeff() > wildfire_threshold) {
      changed_stamp_[static_cast<size_t>(f_var)] = stamp_;
    }
    d_old = d_f;
    ++solved;
    stack.insert(stack.end(), c.children.begin(), c.children.end());
  }
  return solved;
}

}  // namespace loopmap
