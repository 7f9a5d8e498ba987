#include "core/graph/optimizer/path_chi2_tester.h"

#include <utility>
#include <vector>

#include "Eigen/Core"
#include "Eigen/LU"
#include "absl/strings/str_format.h"
#include "core/graph/optimizer/path_covariance_search.h"
#include "core/graph/optimizer/robust_se2_solver.h"

namespace loopmap {

struct PathChi2Tester::State {
  State(const Se2Problem& p, const IncrementalLoopGateOptions& o)
      : problem(p), options(o), paths(p, estimate, o.max_search_nodes) {}
  const Se2Problem& problem;
  const IncrementalLoopGateOptions options;
  std::vector<Pose2> estimate;
  PathCovarianceSearch paths;  // After estimate: it reads it.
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
  PathCovarianceSearch& paths = state_->paths;
  state_->estimate = poses;
  paths.Changed(0);
  paths.ClearLoops();
  for (size_t k = 0; k < problem.edges.size(); ++k) {
    if (keep[k] && !IsOdometryEdge(problem.edges[k])) paths.AddLoop(static_cast<int>(k));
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
        edge.information.inverse() + paths.PathCovariance(static_cast<int>(edge.from.value()),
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
