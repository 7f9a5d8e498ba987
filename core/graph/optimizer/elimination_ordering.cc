#include "core/graph/optimizer/elimination_ordering.h"

#include <algorithm>

#include "Eigen/OrderingMethods"
#include "Eigen/SparseCore"

namespace loopmap {

std::vector<int> ConstrainedAmdOrdering(int num_variables,
                                        const std::vector<std::pair<int, int>>& adjacency,
                                        const std::vector<bool>& last) {
  std::vector<int> order(static_cast<size_t>(num_variables));
  if (num_variables <= 2) {
    for (int k = 0; k < num_variables; ++k) order[static_cast<size_t>(k)] = k;
  } else {
    std::vector<Eigen::Triplet<int>> entries;
    entries.reserve(2 * adjacency.size() + static_cast<size_t>(num_variables));
    for (int k = 0; k < num_variables; ++k) entries.emplace_back(k, k, 1);
    for (const auto& [a, b] : adjacency) {
      entries.emplace_back(a, b, 1);
      entries.emplace_back(b, a, 1);
    }
    Eigen::SparseMatrix<int> pattern(num_variables, num_variables);
    pattern.setFromTriplets(entries.begin(), entries.end());
    Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> permutation;
    Eigen::AMDOrdering<int>()(pattern, permutation);
    // indices()[k] is the k-th variable to eliminate (CSparse's P).
    for (int k = 0; k < num_variables; ++k)
      order[static_cast<size_t>(k)] = permutation.indices()[k];
  }
  if (!last.empty()) {
    std::stable_partition(order.begin(), order.end(),
                          [&](int v) { return !last[static_cast<size_t>(v)]; });
  }
  return order;
}

}  // namespace loopmap
