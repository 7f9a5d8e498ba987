#include "core/graph/optimizer/incremental_smoother.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <numeric>
#include <utility>

#include "absl/strings/str_format.h"
#include "base/status_macros.h"
#include "core/graph/optimizer/elimination_ordering.h"

namespace loopmap {
namespace {

Eigen::Vector3d AsVector(const Pose2& p) { return {p.x, p.y, p.theta}; }

// The first non-finite field of `p`, or nullptr.
const char* NonFiniteField(const Pose2& p) {
  if (!std::isfinite(p.x)) return "x";
  if (!std::isfinite(p.y)) return "y";
  if (!std::isfinite(p.theta)) return "theta";
  return nullptr;
}

int Find(std::vector<int>& parent, int a) {
  while (parent[static_cast<size_t>(a)] != a) {
    a = parent[static_cast<size_t>(a)] =
        parent[static_cast<size_t>(parent[static_cast<size_t>(a)])];
  }
  return a;
}

}  // namespace

absl::Status IncrementalSmootherOptions::Validate() const {
  if (!(relinearize_translation > 0)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "relinearize_translation must be > 0 (+inf disables), got %g", relinearize_translation));
  }
  if (!(relinearize_rotation > 0)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "relinearize_rotation must be > 0 (+inf disables), got %g", relinearize_rotation));
  }
  if (relinearize_skip < 1) {
    return absl::InvalidArgumentError(
        absl::StrFormat("relinearize_skip must be >= 1, got %d", relinearize_skip));
  }
  if (relinearize_top_budget < 0) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "relinearize_top_budget must be >= 0 (0: no limit), got %d", relinearize_top_budget));
  }
  if (!(wildfire_threshold >= 0) || !std::isfinite(wildfire_threshold)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("wildfire_threshold must be finite and >= 0, got %g", wildfire_threshold));
  }
  return absl::OkStatus();
}

absl::StatusOr<IncrementalSmoother> IncrementalSmoother::Create(
    const Pose2& T_world_node0, const IncrementalSmootherOptions& options) {
  LM_RETURN_IF_ERROR(options.Validate());
  if (const char* field = NonFiniteField(T_world_node0)) {
    return absl::InvalidArgumentError(absl::StrFormat("node 0 has a non-finite %s", field));
  }
  IncrementalSmoother smoother(options);
  smoother.theta0_.push_back(AsVector(T_world_node0));
  smoother.delta_.push_back(Eigen::Vector3d::Zero());
  smoother.fixed_.push_back(true);
  smoother.node_edges_.emplace_back();
  smoother.tree_.Grow(1);
  return smoother;
}

absl::Status IncrementalSmoother::ValidateUpdate(const std::vector<Pose2>& new_poses,
                                                 const std::vector<Se2Edge>& new_edges,
                                                 const std::vector<NodeId>& new_anchors) const {
  const int old_n = num_nodes();
  const int n = old_n + static_cast<int>(new_poses.size());
  for (NodeId anchor : new_anchors) {
    if (anchor.value() < old_n || anchor.value() >= n) {
      return absl::InvalidArgumentError(
          absl::StrFormat("anchor %d is not a new node: this update adds nodes [%d, %d)",
                          anchor.value(), old_n, n));
    }
  }
  for (size_t k = 0; k < new_poses.size(); ++k) {
    if (const char* field = NonFiniteField(new_poses[k])) {
      return absl::InvalidArgumentError(absl::StrFormat("new node %d has a non-finite initial %s",
                                                        old_n + static_cast<int>(k), field));
    }
  }
  // Every new node must reach an old one or an anchor through new edges, or
  // its Hessian is singular. Old nodes and new anchors all share set 0.
  std::vector<int> parent(new_poses.size() + 1);
  std::iota(parent.begin(), parent.end(), 0);
  for (NodeId anchor : new_anchors) parent[static_cast<size_t>(anchor.value() - old_n) + 1] = 0;
  auto set_of = [&](int64_t node) { return node < old_n ? 0 : static_cast<int>(node - old_n) + 1; };
  for (size_t k = 0; k < new_edges.size(); ++k) {
    const Se2Edge& e = new_edges[k];
    const int64_t from = e.from.value(), to = e.to.value();
    for (int64_t node : {from, to}) {
      if (node < 0 || node >= n) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "new edge %d (%d -> %d) names node %d, unknown: the graph has nodes [0, %d) after this "
            "update",
            k, from, to, node, n));
      }
    }
    if (from == to) {
      return absl::InvalidArgumentError(
          absl::StrFormat("new edge %d joins node %d to itself", k, from));
    }
    if (const char* field = NonFiniteField(e.T_from_to)) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "new edge %d (%d -> %d) has a non-finite T_from_to.%s", k, from, to, field));
    }
    if (!e.information.allFinite()) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "new edge %d (%d -> %d) has a non-finite information matrix", k, from, to));
    }
    if ((e.information - e.information.transpose()).cwiseAbs().maxCoeff() >
        1e-9 * std::max(1.0, e.information.cwiseAbs().maxCoeff())) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "new edge %d (%d -> %d) has a non-symmetric information matrix", k, from, to));
    }
    if (Eigen::LLT<Eigen::Matrix3d>(e.information).info() != Eigen::Success) {
      return absl::InvalidArgumentError(absl::StrFormat(
          "new edge %d (%d -> %d) has an information matrix that is not positive definite", k, from,
          to));
    }
    parent[static_cast<size_t>(Find(parent, set_of(from)))] = Find(parent, set_of(to));
  }
  for (size_t k = 0; k < new_poses.size(); ++k) {
    if (Find(parent, static_cast<int>(k) + 1) != Find(parent, 0)) {
      return absl::InvalidArgumentError(
          absl::StrFormat("new node %d has no path of new edges to the existing graph",
                          old_n + static_cast<int>(k)));
    }
  }
  return absl::OkStatus();
}

HessianFactor IncrementalSmoother::Linearize(int edge_index) const {
  const Se2Edge& edge = edges_[static_cast<size_t>(edge_index)];
  const int i = static_cast<int>(edge.from.value()), j = static_cast<int>(edge.to.value());
  Eigen::Vector3d e;
  Eigen::Matrix3d J_i, J_j;
  linearizers_[static_cast<size_t>(edge_index)].Evaluate(theta0_[static_cast<size_t>(i)].data(),
                                                         theta0_[static_cast<size_t>(j)].data(), &e,
                                                         &J_i, &J_j);
  HessianFactor f;
  const Eigen::Matrix3d& omega = edge.information;
  const bool fixed_i = fixed_[static_cast<size_t>(i)], fixed_j = fixed_[static_cast<size_t>(j)];
  if (fixed_i && fixed_j) return f;  // No variable: nothing to eliminate.
  if (fixed_i || fixed_j) {
    const Eigen::Matrix3d& J = fixed_i ? J_j : J_i;
    f.keys = {fixed_i ? j : i};
    f.H = J.transpose() * omega * J;
    f.g = J.transpose() * (omega * e);
    return f;
  }
  Eigen::Matrix<double, 3, 6> J;
  J << J_i, J_j;
  f.keys = {i, j};
  f.H = J.transpose() * omega * J;
  f.g = J.transpose() * (omega * e);
  return f;
}

absl::Status IncrementalSmoother::Reeliminate(const std::vector<int>& affected,
                                              const std::vector<bool>& last_var,
                                              double wildfire_threshold,
                                              IncrementalUpdateSummary* summary) {
  std::vector<int> top, orphans;
  tree_.RemoveTop(affected, &top, &orphans);
  std::vector<int> local(theta0_.size(), -1);
  for (size_t k = 0; k < top.size(); ++k) local[static_cast<size_t>(top[k])] = static_cast<int>(k);
  // The edges whose endpoints all lie in the top; the others live on in the
  // orphans' marginals.
  std::vector<HessianFactor> linear;
  std::vector<std::pair<int, int>> adjacency;
  for (int v : top) {
    for (int e : node_edges_[static_cast<size_t>(v)]) {
      const Se2Edge& edge = edges_[static_cast<size_t>(e)];
      const int other =
          static_cast<int>(edge.from.value() == v ? edge.to.value() : edge.from.value());
      const bool fixed_other = fixed_[static_cast<size_t>(other)];
      if (!fixed_other && (local[static_cast<size_t>(other)] < 0 || other < v)) continue;
      linear.push_back(Linearize(e));
      if (!fixed_other) {
        adjacency.emplace_back(local[static_cast<size_t>(v)], local[static_cast<size_t>(other)]);
      }
    }
  }
  std::vector<const HessianFactor*> factors;
  factors.reserve(linear.size() + orphans.size());
  for (const HessianFactor& f : linear) factors.push_back(&f);
  for (int o : orphans) {
    const std::vector<int>& keys = tree_.Marginal(o).keys;
    for (size_t a = 0; a < keys.size(); ++a) {
      for (size_t b = a + 1; b < keys.size(); ++b) {
        adjacency.emplace_back(local[static_cast<size_t>(keys[a])],
                               local[static_cast<size_t>(keys[b])]);
      }
    }
    factors.push_back(&tree_.Marginal(o));
  }
  std::vector<bool> last;
  if (!last_var.empty()) {
    last.resize(top.size());
    for (size_t k = 0; k < top.size(); ++k) last[k] = last_var[static_cast<size_t>(top[k])];
  }
  std::vector<int> ordering = ConstrainedAmdOrdering(static_cast<int>(top.size()), adjacency, last);
  for (int& v : ordering) v = top[static_cast<size_t>(v)];
  LM_RETURN_IF_ERROR(tree_.Eliminate(ordering, factors, orphans));
  summary->top_variables = static_cast<int>(top.size());
  summary->orphans = static_cast<int>(orphans.size());
  summary->solved = tree_.Solve(wildfire_threshold, &delta_);
  return absl::OkStatus();
}

absl::StatusOr<IncrementalUpdateSummary> IncrementalSmoother::Update(
    const std::vector<Pose2>& new_poses, const std::vector<Se2Edge>& new_edges,
    const std::vector<NodeId>& new_anchors) {
  LM_RETURN_IF_ERROR(ValidateUpdate(new_poses, new_edges, new_anchors));
  for (const Pose2& p : new_poses) {
    theta0_.push_back(AsVector(p));
    delta_.push_back(Eigen::Vector3d::Zero());
    fixed_.push_back(false);
  }
  for (NodeId anchor : new_anchors) fixed_[static_cast<size_t>(anchor.value())] = true;
  const size_t n = theta0_.size();
  node_edges_.resize(n);
  tree_.Grow(static_cast<int>(n));
  std::vector<int> affected;
  std::vector<bool> is_affected(n, false), last_var(n, false);
  const std::function<void(int64_t)> affect = [&](int64_t node) {
    if (fixed_[static_cast<size_t>(node)] || is_affected[static_cast<size_t>(node)]) return;
    is_affected[static_cast<size_t>(node)] = true;
    affected.push_back(static_cast<int>(node));
  };
  for (const Se2Edge& edge : new_edges) {
    const int index = static_cast<int>(edges_.size());
    edges_.push_back(edge);
    linearizers_.emplace_back(edge.T_from_to);
    for (int64_t node : {edge.from.value(), edge.to.value()}) {
      node_edges_[static_cast<size_t>(node)].push_back(index);
      affect(node);
      last_var[static_cast<size_t>(node)] = !fixed_[static_cast<size_t>(node)];
    }
  }
  tree_.ClearMarks();
  top_marked_ = tree_.MarkTop(affected, /*commit=*/true);
  IncrementalUpdateSummary summary;
  if (++updates_ % options_.relinearize_skip == 0) Relinearize(affect, &summary);
  LM_RETURN_IF_ERROR(Reeliminate(affected, last_var, options_.wildfire_threshold, &summary));
  return summary;
}

void IncrementalSmoother::Relinearize(const std::function<void(int64_t)>& affect,
                                      IncrementalUpdateSummary* summary) {
  // Candidates by how far past its thresholds the delta went, largest first.
  std::vector<std::pair<double, int>> candidates;
  for (size_t v = 1; v < delta_.size(); ++v) {
    if (fixed_[v]) continue;
    const Eigen::Vector3d& d = delta_[v];
    const double excess = std::max({std::abs(d.x()) / options_.relinearize_translation,
                                    std::abs(d.y()) / options_.relinearize_translation,
                                    std::abs(d.z()) / options_.relinearize_rotation});
    if (excess > 1.0) candidates.emplace_back(excess, static_cast<int>(v));
  }
  std::sort(candidates.begin(), candidates.end(), std::greater<>());
  std::vector<int> touched;
  // Trying every candidate costs a walk to the root each; once a run of them
  // no longer fits, the rest are unlikely to.
  constexpr int kMaxMisses = 32;
  int misses = 0;
  for (size_t k = 0; k < candidates.size(); ++k) {
    const int v = candidates[k].second;
    // v and every variable of an edge on v join the top.
    touched.assign(1, v);
    for (int e : node_edges_[static_cast<size_t>(v)]) {
      const Se2Edge& edge = edges_[static_cast<size_t>(e)];
      const int64_t other = edge.from.value() == v ? edge.to.value() : edge.from.value();
      if (!fixed_[static_cast<size_t>(other)]) touched.push_back(static_cast<int>(other));
    }
    if (options_.relinearize_top_budget > 0) {
      if (misses >= kMaxMisses || top_marked_ >= options_.relinearize_top_budget) {
        summary->deferred += static_cast<int>(candidates.size() - k);
        break;
      }
      const int added = tree_.MarkTop(touched, /*commit=*/false);
      if (top_marked_ + added > options_.relinearize_top_budget) {
        ++summary->deferred;
        ++misses;
        continue;
      }
      misses = 0;
      top_marked_ += tree_.MarkTop(touched, /*commit=*/true);
    }
    Eigen::Vector3d& d = delta_[static_cast<size_t>(v)];
    theta0_[static_cast<size_t>(v)] += d;
    theta0_[static_cast<size_t>(v)].z() = WrapAngle(theta0_[static_cast<size_t>(v)].z());
    d.setZero();
    ++summary->relinearized;
    for (int t : touched) affect(t);
  }
}

absl::StatusOr<IncrementalConvergeSummary> IncrementalSmoother::Converge(int max_passes,
                                                                         double step_tolerance) {
  IncrementalConvergeSummary out;
  out.initial_chi2 = Chi2();
  std::vector<int> all;
  for (size_t v = 0; v < theta0_.size(); ++v) {
    if (!fixed_[v]) all.push_back(static_cast<int>(v));
  }
  while (!all.empty() && out.passes < max_passes && !out.converged) {
    for (int v : all) {
      theta0_[static_cast<size_t>(v)] += delta_[static_cast<size_t>(v)];
      theta0_[static_cast<size_t>(v)].z() = WrapAngle(theta0_[static_cast<size_t>(v)].z());
      delta_[static_cast<size_t>(v)].setZero();
    }
    IncrementalUpdateSummary ignored;
    LM_RETURN_IF_ERROR(Reeliminate(all, {}, 0.0, &ignored));
    out.last_step = 0;
    for (const Eigen::Vector3d& d : delta_)
      out.last_step = std::max(out.last_step, d.cwiseAbs().maxCoeff());
    ++out.passes;
    out.converged = out.last_step <= step_tolerance;
  }
  if (all.empty()) out.converged = true;
  out.final_chi2 = Chi2();
  return out;
}

Pose2 IncrementalSmoother::Estimate(NodeId node) const {
  const Eigen::Vector3d p =
      theta0_[static_cast<size_t>(node.value())] + delta_[static_cast<size_t>(node.value())];
  return {p.x(), p.y(), WrapAngle(p.z())};
}

std::vector<Pose2> IncrementalSmoother::Estimate() const {
  std::vector<Pose2> poses;
  poses.reserve(theta0_.size());
  for (size_t k = 0; k < theta0_.size(); ++k)
    poses.push_back(Estimate(NodeId(static_cast<int64_t>(k))));
  return poses;
}

double IncrementalSmoother::Chi2() const {
  double chi2 = 0;
  for (const Se2Edge& edge : edges_) {
    const Eigen::Vector3d e = Se2EdgeError(edge, Estimate(edge.from), Estimate(edge.to));
    chi2 += e.dot(edge.information * e);
  }
  return chi2;
}

}  // namespace loopmap
