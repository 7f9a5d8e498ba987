// Test-only: a small synthetic SE(2) graph with known truth for the robust
// back-end tests. Two laps of a 10 m x 10 m square (1 m steps, 40 nodes a
// lap), seeded odometry noise, and a true loop from every second-lap node to
// the same place on the first lap. Not part of the library.
#ifndef LOOPMAP_CORE_GRAPH_OPTIMIZER_ROBUST_TEST_GRAPH_H_
#define LOOPMAP_CORE_GRAPH_OPTIMIZER_ROBUST_TEST_GRAPH_H_

#include <numbers>
#include <random>
#include <vector>

#include "core/graph/optimizer/se2_problem.h"

namespace loopmap {

struct RobustTestGraph {
  Se2Problem problem;
  std::vector<Pose2> truth;
};

inline Se2Edge RobustTestEdge(int from, int to, const Pose2& z, double info_xy, double info_th) {
  return {NodeId(from), NodeId(to), to == from + 1 ? EdgeKind::kOdometry : EdgeKind::kLoop, z,
          Eigen::Vector3d(info_xy, info_xy, info_th).asDiagonal()};
}

inline RobustTestGraph MakeTwoLapSquare(unsigned seed = 7) {
  RobustTestGraph g;
  const int lap = 40;
  for (int k = 0; k < 2 * lap + 1; ++k) {
    const int side = (k % lap) / 10, along = k % 10;
    const double h = side * std::numbers::pi / 2;
    const double corners[4][2] = {{0, 0}, {10, 0}, {10, 10}, {0, 10}};
    g.truth.push_back({corners[side][0] + along * std::cos(h),
                       corners[side][1] + along * std::sin(h), WrapAngle(h)});
  }
  std::mt19937 rng(seed);
  std::normal_distribution<double> n_xy(0.0, 0.01), n_th(0.0, 0.002);
  for (int k = 0; k + 1 < static_cast<int>(g.truth.size()); ++k) {
    Pose2 z = Between(g.truth[k], g.truth[k + 1]);
    z = {z.x + n_xy(rng), z.y + n_xy(rng), WrapAngle(z.theta + n_th(rng))};
    g.problem.edges.push_back(RobustTestEdge(k, k + 1, z, 100.0, 1000.0));
  }
  for (int k = lap + 1; k < static_cast<int>(g.truth.size()); ++k) {
    g.problem.edges.push_back(
        RobustTestEdge(k, k - lap, Between(g.truth[k], g.truth[k - lap]), 100.0, 1000.0));
  }
  g.problem.poses.assign(g.truth.size(), Pose2{});
  return g;
}

}  // namespace loopmap

#endif  // LOOPMAP_CORE_GRAPH_OPTIMIZER_ROBUST_TEST_GRAPH_H_
