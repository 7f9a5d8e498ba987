#include "core/graph/optimizer/indexed_frontier.h"

#include <functional>
#include <queue>
#include <random>
#include <vector>

#include "gtest/gtest.h"

namespace loopmap {
namespace {

// Dijkstra-like use (keys only ever lowered, pops interleaved, ties on key)
// pops the live entries in the order a lazy priority_queue does.
TEST(IndexedFrontierTest, PopsInTheOrderOfALazyPriorityQueue) {
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> node_of(0, 199), key_of(0, 50);
  IndexedFrontier frontier;
  for (int round = 0; round < 3; ++round) {  // Reset between searches.
    frontier.Reset(200);
    std::priority_queue<std::pair<double, int>, std::vector<std::pair<double, int>>, std::greater<>>
        lazy;
    std::vector<double> best(200, 1e9);
    std::vector<bool> done(200, false);
    std::vector<std::pair<double, int>> mine, theirs;
    for (int step = 0; step < 2000; ++step) {
      if (step % 3 == 2) {
        if (frontier.empty()) continue;
        const std::pair<double, int> popped = frontier.Pop();
        done[static_cast<size_t>(popped.second)] = true;
        mine.push_back(popped);
        while (!lazy.empty()) {
          const std::pair<double, int> top = lazy.top();
          lazy.pop();
          if (top.first == best[static_cast<size_t>(top.second)]) {
            theirs.push_back(top);
            break;
          }
        }
        continue;
      }
      const int node = node_of(rng);
      const double key = key_of(rng);  // Many ties.
      if (done[static_cast<size_t>(node)] || key >= best[static_cast<size_t>(node)]) continue;
      best[static_cast<size_t>(node)] = key;
      frontier.Push(node, key);
      lazy.push({key, node});
    }
    ASSERT_GT(mine.size(), 100u);
    EXPECT_EQ(mine, theirs) << "round " << round;
  }
}

}  // namespace
}  // namespace loopmap
