// HessianFactor: a dense quadratic 1/2 d^T H d + g^T d over a few variables of
// three degrees of freedom each (the (x, y, theta) deltas of SE(2) poses), the
// information form in which the incremental smoother (incremental_smoother.h)
// eliminates. A linearized edge, and the Schur complement an eliminated
// variable leaves on its separator, are both HessianFactors. The constant term
// is not kept: elimination and back-substitution do not need it.
//
// A value type; thread-compatible.
#ifndef LOOPMAP_CORE_GRAPH_OPTIMIZER_HESSIAN_FACTOR_H_
#define LOOPMAP_CORE_GRAPH_OPTIMIZER_HESSIAN_FACTOR_H_

#include <vector>

#include "Eigen/Core"

namespace loopmap {

struct HessianFactor {
  // Variable ids; block k of H and g belongs to keys[k].
  std::vector<int> keys;
  Eigen::MatrixXd H;  // 3 keys.size() square, symmetric positive semi-definite.
  Eigen::VectorXd g;  // 3 keys.size().
};

}  // namespace loopmap

#endif  // LOOPMAP_CORE_GRAPH_OPTIMIZER_HESSIAN_FACTOR_H_
