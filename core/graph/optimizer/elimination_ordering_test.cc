#include "core/graph/optimizer/elimination_ordering.h"

#include <algorithm>
#include <set>

#include "gtest/gtest.h"

namespace loopmap {
namespace {

// Fill-in edges that eliminating in `order` creates (symbolic elimination).
int Fill(int n, const std::vector<std::pair<int, int>>& edges, const std::vector<int>& order) {
  std::vector<std::set<int>> adj(static_cast<size_t>(n));
  for (auto [a, b] : edges) {
    adj[static_cast<size_t>(a)].insert(b);
    adj[static_cast<size_t>(b)].insert(a);
  }
  std::vector<bool> gone(static_cast<size_t>(n), false);
  int fill = 0;
  for (int v : order) {
    std::vector<int> nbrs;
    for (int u : adj[static_cast<size_t>(v)]) {
      if (!gone[static_cast<size_t>(u)]) nbrs.push_back(u);
    }
    for (size_t i = 0; i < nbrs.size(); ++i) {
      for (size_t j = i + 1; j < nbrs.size(); ++j) {
        fill += adj[static_cast<size_t>(nbrs[i])].insert(nbrs[j]).second ? 1 : 0;
        adj[static_cast<size_t>(nbrs[j])].insert(nbrs[i]);
      }
    }
    gone[static_cast<size_t>(v)] = true;
  }
  return fill;
}

bool IsPermutation(std::vector<int> order, int n) {
  std::sort(order.begin(), order.end());
  for (int k = 0; k < n; ++k) {
    if (order[static_cast<size_t>(k)] != k) return false;
  }
  return static_cast<int>(order.size()) == n;
}

TEST(ConstrainedAmdOrderingTest, OrdersAStarWithoutFill) {
  // Centre 0, leaves 1..7: eliminating the centre before two leaves are left
  // fills in, so this also fails if the permutation were read inverted.
  std::vector<std::pair<int, int>> edges;
  for (int leaf = 1; leaf < 8; ++leaf) edges.emplace_back(0, leaf);
  const std::vector<int> order = ConstrainedAmdOrdering(8, edges, {});
  ASSERT_TRUE(IsPermutation(order, 8));
  EXPECT_EQ(Fill(8, edges, order), 0);
}

TEST(ConstrainedAmdOrderingTest, PutsConstrainedVariablesLast) {
  std::vector<std::pair<int, int>> edges;
  for (int k = 0; k + 1 < 12; ++k) edges.emplace_back(k, k + 1);
  edges.emplace_back(0, 11);  // A ring.
  std::vector<bool> last(12, false);
  last[3] = last[7] = true;
  const std::vector<int> order = ConstrainedAmdOrdering(12, edges, last);
  ASSERT_TRUE(IsPermutation(order, 12));
  EXPECT_TRUE((order[10] == 3 && order[11] == 7) || (order[10] == 7 && order[11] == 3));
  // A ring ordered well fills in one edge per eliminated variable at most.
  EXPECT_LE(Fill(12, edges, order), 12);
}

}  // namespace
}  // namespace loopmap
