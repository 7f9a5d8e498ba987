#include "core/graph/optimizer/se2_gauss_newton.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "Eigen/Core"
#include "Eigen/OrderingMethods"
#include "Eigen/SparseCholesky"
#include "Eigen/SparseCore"
#include "absl/strings/str_format.h"
#include "core/graph/optimizer/elimination_ordering.h"
#include "core/graph/optimizer/se2_edge_linearizer.h"

namespace loopmap {

// The normal equations' pattern for one set of variables: each variable a
// block position (in the fill-reducing order), the upper triangle stored by
// block columns. Column 3b + c holds, for every row block a < b of block
// column b (ascending), rows 3a .. 3a + 2, then rows 3b .. 3b + c of the
// diagonal block, so entry (3a + r, 3b + c) of a stored block lives at
// colptr[3b + c] + 3 * slot + r, slot being a's rank in b's list (the
// diagonal's slot is the list's length).
namespace {

// Gives `matrix` room for a quarter more entries when its storage was just
// sized to fit them exactly (a first analysis, or growth past the room), so
// that a slightly larger pattern later (outlier rejection readmits a few
// loops after its first solve) fits without a reallocation: the first touch
// of a fresh page is a page fault, and a reallocated factor and H pay one
// per page, a cost of the order of the factorisations themselves
// (bench/robust_bench's final_ms and final_pattern_reuses show it).
// Call it before the entries are written: they are not kept.
void KeepHeadroom(Eigen::SparseMatrix<double>* matrix) {
  const Eigen::Index size = matrix->data().size();
  if (size == 0 || matrix->data().allocatedSize() > size) return;
  matrix->data().resize(0);  // Nothing to copy: the new block stays untouched.
  matrix->data().reserve(size + size / 4);
  matrix->data().resize(size);
}

// Where one active edge adds into H: block positions (-1: held) and the slot
// of its off-diagonal block.
struct EdgeSlots {
  int p_from = -1, p_to = -1, slot = -1;
};

// Eigen's LDL^T on a matrix already in its elimination order. Its
// analyzePattern copies the matrix into full symmetric storage even with
// NaturalOrdering (SimplicialCholeskyBase::ordering tests for
// NaturalOrdering<Index>, which cannot be the ordering of an int matrix);
// the protected preordered analysis skips that copy.
class PreorderedLdlt final : public Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Upper,
                                                          Eigen::NaturalOrdering<int>> {
 public:
  void AnalyzePreordered(const Eigen::SparseMatrix<double>& upper) {
    m_P.resize(0);
    m_Pinv.resize(0);
    analyzePattern_preordered(upper, /*doLDLT=*/true);
    KeepHeadroom(&m_matrix);  // The factor's entries are written by factorize.
  }
};

}  // namespace

struct Se2GaussNewton::Pattern {
  std::vector<bool> held;
  std::vector<int> position;   // Per node: block position, or -1.
  std::vector<int> row_start;  // Per block column: start in `rows` (+1 entry).
  std::vector<int> rows;       // Row blocks a < b of each block column, ascending.
  int num_vars = 0;
  Eigen::SparseMatrix<double> H;  // Upper triangle, compressed.
  PreorderedLdlt ldlt;
  bool built = false;

  // Solve's scratch, kept so that repeated solves allocate nothing (see
  // KeepHeadroom: fresh pages are dear here).
  std::vector<char> touched;
  std::vector<EdgeSlots> slots;
  std::vector<Se2EdgeLinearizer> linearizers;
  std::vector<int> node_at;
  std::vector<Pose2> candidate;
  Eigen::VectorXd g, diagonal, scale, lm_diagonal, damping, step;

  // Points slots[k] at the blocks active edge k adds into; false when the
  // pattern has no block for one of them.
  bool FillSlots(const std::vector<Se2Edge>& edges, const std::vector<int>& active);
  // A new pattern for the nodes marked in `touched`, ordered by AMD. Rebuilt
  // in place: the factor's storage is reused, and writing into fresh memory
  // doubled the first factorisation's time (page faults).
  void Rebuild(const std::vector<Se2Edge>& edges, const std::vector<int>& active,
               const std::vector<bool>& held_nodes);
  // H, g and `diagonal` at `poses`.
  void Linearize(const std::vector<Se2Edge>& edges, const std::vector<int>& active,
                 const std::vector<Pose2>& poses);
  // Ceres' Levenberg-Marquardt from *poses (whose active chi2 is `chi2`)
  // into *poses, on this pattern.
  void Minimize(const std::vector<Se2Edge>& edges, const std::vector<int>& active,
                const Se2GaussNewtonOptions& options, double chi2, std::vector<Pose2>* poses,
                Se2GaussNewtonSummary* summary);
  // Index in H's values of the diagonal entry of scalar column `col`.
  int DiagonalIndex(int col) const {
    const int b = col / 3, c = col % 3;
    return H.outerIndexPtr()[col] + 3 * DiagonalSlot(b) + c;
  }

  // Slot of row block a in block column b (a < b), or -1.
  int Slot(int a, int b) const {
    const auto begin = rows.begin() + row_start[b], end = rows.begin() + row_start[b + 1];
    const auto it = std::lower_bound(begin, end, a);
    return it != end && *it == a ? static_cast<int>(it - begin) : -1;
  }
  int DiagonalSlot(int b) const { return row_start[b + 1] - row_start[b]; }
};

namespace {

double ActiveChi2(const std::vector<Se2Edge>& edges, const std::vector<int>& active,
                  const std::vector<Se2EdgeLinearizer>& linearizers,
                  const std::vector<Pose2>& poses) {
  double chi2 = 0.0;
  for (size_t k = 0; k < active.size(); ++k) {
    const Se2Edge& edge = edges[active[k]];
    const Pose2& a = poses[edge.from.value()];
    const Pose2& b = poses[edge.to.value()];
    const double pa[3] = {a.x, a.y, a.theta}, pb[3] = {b.x, b.y, b.theta};
    Eigen::Vector3d e;
    linearizers[k].Evaluate(pa, pb, &e, nullptr, nullptr);
    chi2 += e.dot(edge.information * e);
  }
  return chi2;
}

}  // namespace

Se2GaussNewtonOptions Se2GaussNewtonOptions::From(const Se2OptimizerOptions& options) {
  Se2GaussNewtonOptions out;
  out.max_iterations = options.max_iterations;
  out.function_tolerance = options.function_tolerance;
  out.parameter_tolerance = options.parameter_tolerance;
  out.gradient_tolerance = options.gradient_tolerance;
  out.initial_trust_region_radius = options.initial_trust_region_radius;
  // Ceres' own cap, unless the start is already above it.
  out.max_trust_region_radius = std::max(1e16, options.initial_trust_region_radius);
  return out;
}

absl::Status Se2GaussNewtonOptions::Validate() const {
  if (max_iterations < 0) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "Se2GaussNewtonOptions.max_iterations must be >= 0, got %d", max_iterations));
  }
  if (!(function_tolerance >= 0.0) || !(parameter_tolerance >= 0.0)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "Se2GaussNewtonOptions: function_tolerance (%g) and parameter_tolerance (%g) must be >= 0",
        function_tolerance, parameter_tolerance));
  }
  return absl::OkStatus();
}

Se2GaussNewton::Se2GaussNewton() = default;
Se2GaussNewton::~Se2GaussNewton() = default;
Se2GaussNewton::Se2GaussNewton(Se2GaussNewton&&) noexcept = default;
Se2GaussNewton& Se2GaussNewton::operator=(Se2GaussNewton&&) noexcept = default;

bool Se2GaussNewton::Pattern::FillSlots(const std::vector<Se2Edge>& edges,
                                        const std::vector<int>& active) {
  for (size_t k = 0; k < active.size(); ++k) {
    const Se2Edge& edge = edges[active[k]];
    EdgeSlots& s = slots[k];
    s.p_from = position[edge.from.value()];
    s.p_to = position[edge.to.value()];
    s.slot = -1;
    if (s.p_from < 0 || s.p_to < 0 || s.p_from == s.p_to) continue;
    s.slot = Slot(std::min(s.p_from, s.p_to), std::max(s.p_from, s.p_to));
    if (s.slot < 0) return false;
  }
  return true;
}

void Se2GaussNewton::Pattern::Rebuild(const std::vector<Se2Edge>& edges,
                                      const std::vector<int>& active,
                                      const std::vector<bool>& held_nodes) {
  held = held_nodes;
  const int n = static_cast<int>(held_nodes.size());
  std::vector<int> var_of_node(n, -1), node_of_var;
  for (int v = 0; v < n; ++v) {
    if (!touched[v]) continue;
    var_of_node[v] = static_cast<int>(node_of_var.size());
    node_of_var.push_back(v);
  }
  num_vars = static_cast<int>(node_of_var.size());
  std::vector<std::pair<int, int>> adjacency;
  auto adjoin = [&](int k) {
    const int a = var_of_node[edges[k].from.value()], b = var_of_node[edges[k].to.value()];
    if (a >= 0 && b >= 0 && a != b) adjacency.emplace_back(a, b);
  };
  for (int k : active) adjoin(k);
  const std::vector<int> order = ConstrainedAmdOrdering(num_vars, adjacency, {});
  position.assign(n, -1);
  for (int k = 0; k < num_vars; ++k) position[node_of_var[order[k]]] = k;
  // Row blocks per block column, from the positions.
  std::vector<std::pair<int, int>> blocks;  // (column b, row a < b).
  blocks.reserve(adjacency.size());
  for (const auto& [va, vb] : adjacency) {
    const int a = position[node_of_var[va]], b = position[node_of_var[vb]];
    blocks.emplace_back(std::max(a, b), std::min(a, b));
  }
  std::sort(blocks.begin(), blocks.end());
  blocks.erase(std::unique(blocks.begin(), blocks.end()), blocks.end());
  row_start.assign(num_vars + 1, 0);
  rows.resize(blocks.size());
  for (const auto& [b, a] : blocks) ++row_start[b + 1];
  for (int b = 0; b < num_vars; ++b) row_start[b + 1] += row_start[b];
  for (size_t k = 0; k < blocks.size(); ++k) rows[k] = blocks[k].second;
  // The scalar upper triangle.
  const int dim = 3 * num_vars;
  const int64_t nnz = 9 * static_cast<int64_t>(blocks.size()) + 6 * num_vars;
  H.resize(dim, dim);
  H.resizeNonZeros(nnz);
  KeepHeadroom(&H);
  int* outer = H.outerIndexPtr();
  int* inner = H.innerIndexPtr();
  int at = 0;
  for (int b = 0; b < num_vars; ++b) {
    for (int c = 0; c < 3; ++c) {
      outer[3 * b + c] = at;
      for (int r = row_start[b]; r < row_start[b + 1]; ++r) {
        for (int i = 0; i < 3; ++i) inner[at++] = 3 * rows[r] + i;
      }
      for (int i = 0; i <= c; ++i) inner[at++] = 3 * b + i;
    }
  }
  outer[dim] = at;
  std::fill(H.valuePtr(), H.valuePtr() + nnz, 0.0);
  ldlt.AnalyzePreordered(H);
  built = true;
}

void Se2GaussNewton::Pattern::Linearize(const std::vector<Se2Edge>& edges,
                                        const std::vector<int>& active,
                                        const std::vector<Pose2>& poses) {
  const int dim = 3 * num_vars;
  const int* outer = H.outerIndexPtr();
  double* value = H.valuePtr();
  const int64_t nnz = outer[dim];
  std::fill(value, value + nnz, 0.0);
  g.setZero();
  for (size_t k = 0; k < active.size(); ++k) {
    const Se2Edge& edge = edges[active[k]];
    const EdgeSlots& s = slots[k];
    if (s.p_from < 0 && s.p_to < 0) continue;
    const Pose2& a = poses[edge.from.value()];
    const Pose2& b = poses[edge.to.value()];
    const double pa[3] = {a.x, a.y, a.theta}, pb[3] = {b.x, b.y, b.theta};
    Eigen::Vector3d e;
    Eigen::Matrix3d J_from, J_to;
    linearizers[k].Evaluate(pa, pb, &e, &J_from, &J_to);
    const Eigen::Matrix3d OJ_from = edge.information * J_from;
    const Eigen::Matrix3d OJ_to = edge.information * J_to;
    auto add_diagonal = [&](int q, const Eigen::Matrix3d& J, const Eigen::Matrix3d& OJ) {
      const Eigen::Matrix3d Hqq = J.transpose() * OJ;
      const int base = 3 * DiagonalSlot(q);
      for (int c = 0; c < 3; ++c) {
        for (int r = 0; r <= c; ++r) value[outer[3 * q + c] + base + r] += Hqq(r, c);
      }
      g.segment<3>(3 * q) += OJ.transpose() * e;
    };
    if (s.p_from >= 0) add_diagonal(s.p_from, J_from, OJ_from);
    if (s.p_to >= 0) add_diagonal(s.p_to, J_to, OJ_to);
    if (s.slot < 0) continue;
    // Block (row a, column b) with a < b.
    const bool from_first = s.p_from < s.p_to;
    const Eigen::Matrix3d M = from_first ? Eigen::Matrix3d(J_from.transpose() * OJ_to)
                                         : Eigen::Matrix3d(J_to.transpose() * OJ_from);
    const int col = from_first ? s.p_to : s.p_from;
    for (int c = 0; c < 3; ++c) {
      double* column = value + outer[3 * col + c] + 3 * s.slot;
      for (int r = 0; r < 3; ++r) column[r] += M(r, c);
    }
  }
  for (int col = 0; col < dim; ++col) diagonal[col] = value[DiagonalIndex(col)];
}

void Se2GaussNewton::Pattern::Minimize(const std::vector<Se2Edge>& edges,
                                       const std::vector<int>& active,
                                       const Se2GaussNewtonOptions& options, double chi2,
                                       std::vector<Pose2>* poses, Se2GaussNewtonSummary* summary) {
  const int dim = 3 * num_vars;
  double* value = H.valuePtr();
  g.resize(dim);
  diagonal.resize(dim);
  node_at.assign(num_vars, 0);
  for (int v = 0; v < static_cast<int>(poses->size()); ++v) {
    if (position[v] >= 0) node_at[position[v]] = v;
  }
  // Ceres' trust-region Levenberg-Marquardt loop (trust_region_minimizer.cc
  // and levenberg_marquardt_strategy.cc of Ceres 2.1), step for step: Jacobi
  // scaling s = 1 / (1 + sqrt(diag H)) fixed at the start, the LM diagonal
  // clamp(s^2 diag H, 1e-6, 1e32) / radius in scaled space (so H_ii gains
  // that over s_i^2), the tests in Ceres' order, a step kept when its cost
  // decrease is above 1e-3 of the model's, and Ceres' radius updates. With
  // the default radius the damping is ~1e-12 relative: Gauss-Newton.
  constexpr double kMinDiagonal = 1e-6, kMaxDiagonal = 1e32;
  constexpr double kMinRelativeDecrease = 1e-3, kMinRadius = 1e-32;
  constexpr int kMaxConsecutiveInvalidSteps = 5;
  Linearize(edges, active, *poses);
  scale.resize(dim);
  lm_diagonal.resize(dim);
  damping.resize(dim);
  for (int col = 0; col < dim; ++col) scale[col] = 1.0 / (1.0 + std::sqrt(diagonal[col]));
  auto gradient_small = [&] { return g.cwiseAbs().maxCoeff() <= options.gradient_tolerance; };
  double radius = options.initial_trust_region_radius, decrease_factor = 2.0;
  double x_norm = -1.0;  // Ceres' x_norm_: unset until the first kept step.
  bool reuse_diagonal = false;
  int invalid_steps = 0;
  candidate = *poses;
  double cost = 0.5 * chi2;
  if (gradient_small()) summary->converged = true;
  while (!summary->converged && summary->iterations < options.max_iterations) {
    if (!reuse_diagonal) {
      for (int col = 0; col < dim; ++col) {
        lm_diagonal[col] =
            std::clamp(scale[col] * scale[col] * diagonal[col], kMinDiagonal, kMaxDiagonal);
      }
    }
    for (int col = 0; col < dim; ++col) {
      damping[col] = lm_diagonal[col] / (radius * scale[col] * scale[col]);
      value[DiagonalIndex(col)] = diagonal[col] + damping[col];
    }
    ldlt.factorize(H);
    double model_cost_change = 0.0;
    if (ldlt.info() == Eigen::Success) {
      step = ldlt.solve(-g);
      // -(g.step + step' H step / 2) with H step = -g - damping .* step.
      model_cost_change =
          -0.5 * g.dot(step) + 0.5 * (damping.array() * step.array().square()).sum();
    }
    ++summary->iterations;
    if (!(model_cost_change > 0.0) || !step.allFinite()) {  // Ceres' invalid step.
      if (++invalid_steps >= kMaxConsecutiveInvalidSteps) break;
      radius /= decrease_factor;
      decrease_factor *= 2.0;
      reuse_diagonal = true;
      if (radius <= kMinRadius) break;
      continue;
    }
    invalid_steps = 0;
    for (int q = 0; q < num_vars; ++q) {
      const Pose2& x = (*poses)[node_at[q]];
      candidate[node_at[q]] = {x.x + step[3 * q], x.y + step[3 * q + 1], x.theta + step[3 * q + 2]};
    }
    const double step_norm = step.norm();
    if (step_norm <= options.parameter_tolerance * (x_norm + options.parameter_tolerance)) {
      --summary->iterations;  // Ceres ends before recording this iteration.
      summary->converged = true;
      break;
    }
    const double candidate_chi2 = ActiveChi2(edges, active, linearizers, candidate);
    const double candidate_cost =
        std::isfinite(candidate_chi2) ? 0.5 * candidate_chi2 : std::numeric_limits<double>::max();
    if (std::abs(cost - candidate_cost) <= options.function_tolerance * cost) {
      --summary->iterations;
      summary->converged = true;
      break;
    }
    const double relative_decrease = (cost - candidate_cost) / model_cost_change;
    if (relative_decrease > kMinRelativeDecrease) {
      double x_norm2 = 0.0;
      for (int q = 0; q < num_vars; ++q) {
        Pose2& x = (*poses)[node_at[q]];
        x = candidate[node_at[q]];
        x_norm2 += x.x * x.x + x.y * x.y + x.theta * x.theta;
      }
      x_norm = std::sqrt(x_norm2);
      chi2 = candidate_chi2;
      cost = candidate_cost;
      Linearize(edges, active, *poses);
      radius =
          std::min(options.max_trust_region_radius,
                   radius / std::max(1.0 / 3.0, 1.0 - std::pow(2.0 * relative_decrease - 1.0, 3)));
      decrease_factor = 2.0;
      reuse_diagonal = false;
      if (gradient_small()) summary->converged = true;
    } else {
      radius /= decrease_factor;
      decrease_factor *= 2.0;
      reuse_diagonal = true;
    }
    if (radius <= kMinRadius) {
      summary->converged = true;
      break;
    }
  }
  for (int q = 0; q < num_vars; ++q) {
    Pose2& x = (*poses)[node_at[q]];
    x.theta = WrapAngle(x.theta);
  }
  summary->final_chi2 = chi2;
}

absl::StatusOr<Se2GaussNewtonSummary> Se2GaussNewton::Solve(const std::vector<Se2Edge>& edges,
                                                            const std::vector<int>& active,
                                                            const std::vector<bool>& held,
                                                            const Se2GaussNewtonOptions& options,
                                                            std::vector<Pose2>* poses) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  const int n = static_cast<int>(poses->size());
  if (static_cast<int>(held.size()) != n) {
    return absl::InvalidArgumentError(
        absl::StrFormat("Se2GaussNewton::Solve: held has %d entries for %d poses", held.size(), n));
  }
  auto check = [&](int k) -> absl::Status {
    if (k < 0 || k >= static_cast<int>(edges.size())) {
      return absl::InvalidArgumentError(
          absl::StrFormat("Se2GaussNewton::Solve: edge index %d of %d", k, edges.size()));
    }
    const Se2Edge& edge = edges[k];
    if (edge.from.value() < 0 || edge.from.value() >= n || edge.to.value() < 0 ||
        edge.to.value() >= n) {
      return absl::InvalidArgumentError(
          absl::StrFormat("Se2GaussNewton::Solve: edge %d (%d -> %d) names a node outside [0, %d)",
                          k, edge.from.value(), edge.to.value(), n));
    }
    return absl::OkStatus();
  };
  if (pattern_ == nullptr) pattern_ = std::make_unique<Pattern>();
  std::vector<char>& touched = pattern_->touched;
  touched.assign(n, 0);
  for (int k : active) {
    if (absl::Status s = check(k); !s.ok()) return s;
    for (int64_t node : {edges[k].from.value(), edges[k].to.value()}) {
      if (!held[node]) touched[node] = 1;
    }
  }

  // Reuse the pattern when it has exactly these variables and a block for
  // every active edge (an edge gone since leaves zeros behind).
  Se2GaussNewtonSummary summary;
  std::vector<EdgeSlots>& slots = pattern_->slots;
  std::vector<Se2EdgeLinearizer>& linearizers = pattern_->linearizers;
  if (slots.capacity() < active.size()) {  // With room, as KeepHeadroom.
    slots.reserve(active.size() + active.size() / 4);
    linearizers.reserve(active.size() + active.size() / 4);
  }
  slots.assign(active.size(), EdgeSlots{});
  bool reuse = pattern_->built && pattern_->held == held;
  if (reuse) {
    for (int v = 0; v < n && reuse; ++v) reuse = (pattern_->position[v] >= 0) == (touched[v] != 0);
  }
  reuse = reuse && pattern_->FillSlots(edges, active);
  summary.reused_pattern = reuse;
  if (!reuse) {
    pattern_->Rebuild(edges, active, held);
    pattern_->FillSlots(edges, active);
  }
  Pattern& p = *pattern_;
  summary.variables = p.num_vars;

  linearizers.clear();
  for (int k : active) linearizers.emplace_back(edges[k].T_from_to);
  const double chi2 = ActiveChi2(edges, active, linearizers, *poses);
  summary.initial_chi2 = chi2;
  summary.final_chi2 = chi2;
  if (p.num_vars == 0) {
    summary.converged = true;
    return summary;
  }
  p.Minimize(edges, active, options, chi2, poses, &summary);
  return summary;
}

}  // namespace loopmap
