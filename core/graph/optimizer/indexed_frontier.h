// IndexedFrontier: a Dijkstra search's frontier, an indexed 4-ary min-heap of
// dense node ids by (key, node) with one entry per node (a better key moves
// it up), so no stale entries are popped and the heap stays the frontier's
// size. It pops the live (key, node) pairs in the same order as a lazy
// std::priority_queue with greater<> does, which skips its stale ones; the
// walk of incremental_loop_gate.h depends on that order. Not thread-safe.
#ifndef LOOPMAP_CORE_GRAPH_OPTIMIZER_INDEXED_FRONTIER_H_
#define LOOPMAP_CORE_GRAPH_OPTIMIZER_INDEXED_FRONTIER_H_

#include <algorithm>
#include <utility>
#include <vector>

namespace loopmap {

class IndexedFrontier {
 public:
  // Empties it (of what the last search left) for nodes [0, num_nodes).
  void Reset(int num_nodes) {
    for (const auto& item : heap_) slot_[item.second] = -1;
    heap_.clear();
    if (static_cast<int>(slot_.size()) < num_nodes) slot_.resize(num_nodes, -1);
  }
  bool empty() const { return heap_.empty(); }
  // Inserts `node` or lowers its key (the caller only ever lowers it).
  void Push(int node, double key) {
    int at = slot_[node];
    if (at < 0) {
      at = static_cast<int>(heap_.size());
      heap_.push_back({key, node});
    } else {
      heap_[at].first = key;
    }
    SiftUp(at);
  }
  std::pair<double, int> Pop() {
    const std::pair<double, int> top = heap_.front();
    slot_[top.second] = -1;
    const std::pair<double, int> last = heap_.back();
    heap_.pop_back();
    const int n = static_cast<int>(heap_.size());
    if (n > 0) {
      int at = 0;
      for (;;) {
        const int first = 4 * at + 1;
        if (first >= n) break;
        int best = first;
        const int end = std::min(first + 4, n);
        for (int c = first + 1; c < end; ++c) best = Less(heap_[c], heap_[best]) ? c : best;
        if (!Less(heap_[best], last)) break;
        Place(at, heap_[best]);
        at = best;
      }
      Place(at, last);
    }
    return top;
  }

 private:
  static bool Less(const std::pair<double, int>& a, const std::pair<double, int>& b) {
    return a.first < b.first || (a.first == b.first && a.second < b.second);
  }
  void Place(int at, const std::pair<double, int>& item) {
    heap_[at] = item;
    slot_[item.second] = at;
  }
  void SiftUp(int at) {
    const std::pair<double, int> item = heap_[at];
    while (at > 0) {
      const int parent = (at - 1) / 4;
      if (!Less(item, heap_[parent])) break;
      Place(at, heap_[parent]);
      at = parent;
    }
    Place(at, item);
  }
  std::vector<std::pair<double, int>> heap_;
  std::vector<int> slot_;  // Per node: index in heap_, or -1.
};

}  // namespace loopmap

#endif  // LOOPMAP_CORE_GRAPH_OPTIMIZER_INDEXED_FRONTIER_H_
