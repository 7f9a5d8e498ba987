#include "core/graph/optimizer/se2_initialization.h"

#include <deque>

#include "absl/strings/str_format.h"

namespace loopmap {
namespace {

// Adjacency as (edge index, forward?) per node, in edge order.
struct Incidence {
  int edge;
  bool forward;  // True when the node is the edge's `from`.
};

std::vector<std::vector<Incidence>> BuildIncidence(const Se2Problem& problem, bool odometry_only) {
  std::vector<std::vector<Incidence>> adjacency(problem.poses.size());
  for (size_t k = 0; k < problem.edges.size(); ++k) {
    const Se2Edge& e = problem.edges[k];
    if (odometry_only && e.to.value() != e.from.value() + 1) continue;
    adjacency[e.from.value()].push_back({static_cast<int>(k), true});
    adjacency[e.to.value()].push_back({static_cast<int>(k), false});
  }
  return adjacency;
}

int RootOf(const Se2Problem& problem) {
  return problem.fixed.empty() ? 0 : static_cast<int>(problem.fixed.front().value());
}

// BFS from the root over `adjacency`, composing measurements; only nodes not
// yet marked `placed` are assigned.
void Propagate(const Se2Problem& problem, const std::vector<std::vector<Incidence>>& adjacency,
               std::vector<Pose2>& poses, std::vector<bool>& placed, int root) {
  std::deque<int> queue;
  // Every already-placed node is a source, so a second pass extends the first.
  for (size_t k = 0; k < placed.size(); ++k) {
    if (placed[k]) queue.push_back(static_cast<int>(k));
  }
  if (queue.empty()) {
    placed[root] = true;
    queue.push_back(root);
  }
  while (!queue.empty()) {
    const int node = queue.front();
    queue.pop_front();
    for (const Incidence& inc : adjacency[node]) {
      const Se2Edge& e = problem.edges[inc.edge];
      const int other = static_cast<int>(inc.forward ? e.to.value() : e.from.value());
      if (placed[other]) continue;
      poses[other] = inc.forward ? Compose(poses[node], e.T_from_to)
                                 : Compose(poses[node], Inverse(e.T_from_to));
      placed[other] = true;
      queue.push_back(other);
    }
  }
}

}  // namespace

absl::StatusOr<Se2Initialization> ParseSe2Initialization(std::string_view name) {
  if (name == "file") return Se2Initialization::kFromProblem;
  if (name == "odometry") return Se2Initialization::kOdometry;
  if (name == "tree") return Se2Initialization::kSpanningTree;
  return absl::InvalidArgumentError(
      absl::StrFormat("unknown initialisation \"%s\" (want tree, file or odometry)", name));
}

std::string_view Se2InitializationName(Se2Initialization init) {
  switch (init) {
    case Se2Initialization::kFromProblem:
      return "file";
    case Se2Initialization::kOdometry:
      return "odometry";
    case Se2Initialization::kSpanningTree:
      return "tree";
  }
  return "unknown";
}

std::vector<Pose2> InitialSe2Poses(const Se2Problem& problem, Se2Initialization init) {
  std::vector<Pose2> poses = problem.poses;
  if (init == Se2Initialization::kFromProblem || poses.empty()) return poses;
  const int root = RootOf(problem);
  std::vector<bool> placed(poses.size(), false);
  placed[root] = true;
  if (init == Se2Initialization::kOdometry) {
    Propagate(problem, BuildIncidence(problem, /*odometry_only=*/true), poses, placed, root);
  }
  Propagate(problem, BuildIncidence(problem, /*odometry_only=*/false), poses, placed, root);
  return poses;
}

}  // namespace loopmap
