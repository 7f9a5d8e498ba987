#include "core/graph/optimizer/false_loop_injector.h"

#include <algorithm>
#include <random>

#include "absl/strings/str_format.h"

namespace loopmap {

absl::Status FalseLoopOptions::Validate() const {
  if (count < 0) return absl::InvalidArgumentError("FalseLoopOptions.count must be >= 0");
  if (local_window < 2) {
    return absl::InvalidArgumentError("FalseLoopOptions.local_window must be >= 2");
  }
  if (group_size < 1) return absl::InvalidArgumentError("FalseLoopOptions.group_size must be >= 1");
  if (!(sigma_xy >= 0) || !(sigma_theta >= 0) || !(information_diagonal > 0)) {
    return absl::InvalidArgumentError(
        "FalseLoopOptions sigmas must be >= 0 and information_diagonal > 0");
  }
  return absl::OkStatus();
}

absl::StatusOr<InjectedProblem> InjectFalseLoops(const Se2Problem& problem,
                                                 const FalseLoopOptions& options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  const int n = problem.num_nodes();
  if (n < 4) {
    return absl::InvalidArgumentError(
        absl::StrFormat("cannot inject false loops into a graph of %d nodes", n));
  }
  std::mt19937_64 rng(options.seed);
  std::uniform_int_distribution<int> node(0, n - 1);
  std::normal_distribution<double> xy(0.0, options.sigma_xy), th(0.0, options.sigma_theta);
  InjectedProblem out{problem, {}};
  const Eigen::Matrix3d information = options.information_diagonal * Eigen::Matrix3d::Identity();
  auto add = [&](int i, int j, const Pose2& z) {
    out.injected.push_back(static_cast<int>(out.problem.edges.size()));
    out.problem.edges.push_back({NodeId(i), NodeId(j), EdgeKind::kLoop, z, information});
  };
  while (static_cast<int>(out.injected.size()) < options.count) {
    int i = node(rng), j;
    if (options.mode == FalseLoopOptions::Mode::kLocal) {
      std::uniform_int_distribution<int> offset(-options.local_window, options.local_window);
      j = std::clamp(i + offset(rng), 0, n - 1);
    } else {
      j = node(rng);
    }
    if (std::abs(i - j) <= 1) continue;
    const Pose2 z{xy(rng), xy(rng), WrapAngle(th(rng))};
    if (options.mode == FalseLoopOptions::Mode::kGrouped) {
      for (int k = 0;
           k < options.group_size && static_cast<int>(out.injected.size()) < options.count; ++k) {
        if (i + k >= n || j + k >= n) break;
        add(i + k, j + k, z);
      }
    } else {
      add(i, j, z);
    }
  }
  return out;
}

std::string_view FalseLoopModeName(FalseLoopOptions::Mode mode) {
  switch (mode) {
    case FalseLoopOptions::Mode::kRandom:
      return "random";
    case FalseLoopOptions::Mode::kLocal:
      return "local";
    case FalseLoopOptions::Mode::kGrouped:
      return "grouped";
  }
  return "unknown";
}

}  // namespace loopmap
