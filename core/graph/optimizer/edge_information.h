// An engine edge's information matrix, and the information of a covariance a
// robot states.
//
// A GraphEdge carries the information its source stated (a robot's odometry
// or loop covariance, inverted here; an imported file's, which `loopmap
// import` sends as a covariance) or only its sigmas, whose information is
// diag(1/v^2, 1/v^2, 1/theta_sigma^2). Stated information matters where it is
// anisotropic: intel imported through the server's write path with its edges
// read as isotropic ends above the optimum of the file's edges, and read
// whole at it (bench/server_backend_bench, Ceres: chi2_file_edges against
// file_optimum_chi2).
#ifndef LOOPMAP_CORE_GRAPH_OPTIMIZER_EDGE_INFORMATION_H_
#define LOOPMAP_CORE_GRAPH_OPTIMIZER_EDGE_INFORMATION_H_

#include <array>
#include <optional>

#include "Eigen/Core"
#include "core/graph/pose_graph.h"

namespace loopmap {

// The edge's information in its measurement frame: the stated one, else from
// its sigmas, each floored at `min_sigma` so a zero stays finite.
Eigen::Matrix3d EdgeInformation(const GraphEdge& edge, double min_sigma);

// The inverse of a row-major 3x3 covariance over (x, y, theta), as g2o's
// upper triangle, with its eigenvalues floored at min_sigma^2 (a robot stating
// a variance of zero means "very sure", not "infinitely"). nullopt when it is
// not symmetric (to 1e-9 relative) or has a negative or non-finite
// eigenvalue: the caller falls back to the sigmas.
std::optional<std::array<double, 6>> InformationFromCovariance(
    const std::array<double, 9>& covariance, double min_sigma);

// States `covariance` (row-major, over x, y, theta) on `edge`: its sigmas,
// read per axis (the larger of x and y), summarise it for relaxation and path
// variances, each floored at min_sigma, and the optimiser reads it whole
// (InformationFromCovariance; absent when that refuses it, so the sigmas
// stand).
void SetEdgeCovariance(const std::array<double, 9>& covariance, double min_sigma, GraphEdge& edge);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_GRAPH_OPTIMIZER_EDGE_INFORMATION_H_
