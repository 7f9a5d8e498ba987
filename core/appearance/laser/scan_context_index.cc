#include "core/appearance/laser/scan_context_index.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numeric>
#include <utility>

#include "absl/strings/str_cat.h"

namespace loopmap {
namespace {

[[noreturn]] void Die(const std::string& message) {
  std::fprintf(stderr, "ScanContextIndex: %s\n", message.c_str());
  std::abort();
}

// (squared distance, id): the order of results and of the candidate heap.
struct Keyed {
  float d2;
  NodeId id;
  uint32_t slot;
  bool operator<(const Keyed& o) const {
    return d2 < o.d2 || (d2 == o.d2 && id.value() < o.id.value());
  }
};

// A bounded max-heap of the n best (smallest) Keyed values.
class BestN {
 public:
  explicit BestN(size_t n) : n_(n) { heap_.reserve(n + 1); }
  bool Full() const { return heap_.size() >= n_; }
  float WorstD2() const { return heap_.front().d2; }
  // True if `k` would enter (so the caller may then consult `keep`).
  bool WouldEnter(const Keyed& k) const { return !Full() || k < heap_.front(); }
  void Push(const Keyed& k) {
    heap_.push_back(k);
    std::push_heap(heap_.begin(), heap_.end());
    if (heap_.size() > n_) {
      std::pop_heap(heap_.begin(), heap_.end());
      heap_.pop_back();
    }
  }
  std::vector<Keyed> Sorted() && {
    std::sort_heap(heap_.begin(), heap_.end());
    return std::move(heap_);
  }

 private:
  size_t n_;
  std::vector<Keyed> heap_;
};

float SquaredDistance(const float* a, const float* b, int dims) {
  float sum = 0.f;
  for (int i = 0; i < dims; ++i) {
    const float d = a[i] - b[i];
    sum += d * d;
  }
  return sum;
}

}  // namespace

absl::Status ScanContextIndexOptions::Validate() const {
  if (num_candidates < 1 || !(min_common_fraction > 0.0 && min_common_fraction <= 1.0) ||
      (search_radius && *search_radius < 0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("invalid ScanContextIndexOptions: num_candidates ", num_candidates,
                     " (>= 1), min_common_fraction ", min_common_fraction,
                     " ((0, 1]), search_radius ", search_radius.value_or(0), " (unset or >= 0)"));
  }
  return absl::OkStatus();
}

ScanContextIndex::ScanContextIndex(const ScanContextIndexOptions& options) : options_(options) {
  if (absl::Status s = options_.Validate(); !s.ok()) Die(s.ToString());
}

void ScanContextIndex::Add(NodeId id, ScanContext descriptor) {
  if (!id.valid()) Die("invalid node id");
  if (descriptor.ring_key.empty() ||
      descriptor.cells.size() !=
          static_cast<size_t>(descriptor.num_rings) * descriptor.num_sectors) {
    Die(absl::StrCat("node ", id.value(), ": malformed descriptor"));
  }
  if (!descriptors_.empty() && (descriptor.num_rings != descriptors_[0].num_rings ||
                                descriptor.num_sectors != descriptors_[0].num_sectors)) {
    Die(absl::StrCat("node ", id.value(), ": grid differs from the index's"));
  }
  if (!id_set_.insert(id).second) Die(absl::StrCat("node ", id.value(), " added twice"));
  key_dims_ = descriptor.num_rings;
  ids_.push_back(id);
  keys_.insert(keys_.end(), descriptor.ring_key.begin(), descriptor.ring_key.end());
  descriptors_.push_back(std::move(descriptor));
  const size_t tail = ids_.size() - tree_size_;
  if (tail > std::max<size_t>(256, tree_size_ / 4)) Rebuild();
}

void ScanContextIndex::Rebuild() {
  tree_size_ = static_cast<uint32_t>(ids_.size());
  order_.resize(tree_size_);
  std::iota(order_.begin(), order_.end(), 0u);
  tree_.clear();
  tree_.reserve(2 * (tree_size_ / kLeafSize + 1));
  BuildNode(0, static_cast<int32_t>(tree_size_));
}

int32_t ScanContextIndex::BuildNode(int32_t begin, int32_t end) {
  const int32_t index = static_cast<int32_t>(tree_.size());
  tree_.push_back({begin, end, -1, -1, -1, 0.f});
  if (end - begin <= kLeafSize) return index;
  int best_dim = 0;
  float best_spread = -1.f;
  for (int d = 0; d < key_dims_; ++d) {
    float lo = keys_[static_cast<size_t>(order_[begin]) * key_dims_ + d], hi = lo;
    for (int32_t i = begin + 1; i < end; ++i) {
      const float v = keys_[static_cast<size_t>(order_[i]) * key_dims_ + d];
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    if (hi - lo > best_spread) {
      best_spread = hi - lo;
      best_dim = d;
    }
  }
  if (best_spread <= 0.f) return index;  // All keys equal: keep one leaf.
  const int32_t mid = begin + (end - begin) / 2;
  auto key = [&](uint32_t slot) { return keys_[static_cast<size_t>(slot) * key_dims_ + best_dim]; };
  std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end,
                   [&](uint32_t a, uint32_t b) { return key(a) < key(b); });
  const float split = key(order_[mid]);
  const int32_t left = BuildNode(begin, mid);
  const int32_t right = BuildNode(mid, end);
  tree_[index].left = left;
  tree_[index].right = right;
  tree_[index].dim = best_dim;
  tree_[index].split = split;
  return index;
}

std::vector<std::pair<uint32_t, float>> ScanContextIndex::NearestSlots(
    const ScanContext& query, size_t n, absl::FunctionRef<bool(NodeId)> keep) const {
  std::vector<std::pair<uint32_t, float>> out;
  if (n == 0 || ids_.empty()) return out;
  if (static_cast<int>(query.ring_key.size()) != key_dims_) {
    Die(absl::StrCat("query ring key has ", query.ring_key.size(), " entries, index ", key_dims_));
  }
  const float* q = query.ring_key.data();
  BestN best(n);
  auto offer = [&](uint32_t slot) {
    const Keyed k{SquaredDistance(q, &keys_[static_cast<size_t>(slot) * key_dims_], key_dims_),
                  ids_[slot], slot};
    if (best.WouldEnter(k) && keep(k.id)) best.Push(k);
  };
  // Depth-first, nearer child first; a far child is skipped when its
  // half-space lies strictly beyond the current n-th distance.
  struct Pending {
    int32_t node;
    float plane_d2;
  };
  std::vector<Pending> stack;
  if (!tree_.empty()) stack.push_back({0, 0.f});
  while (!stack.empty()) {
    const Pending p = stack.back();
    stack.pop_back();
    if (best.Full() && p.plane_d2 > best.WorstD2()) continue;
    const TreeNode& node = tree_[p.node];
    if (node.dim < 0) {
      for (int32_t i = node.begin; i < node.end; ++i) offer(order_[i]);
      continue;
    }
    const float diff = q[node.dim] - node.split;
    const int32_t near_child = diff < 0.f ? node.left : node.right;
    const int32_t far_child = diff < 0.f ? node.right : node.left;
    stack.push_back({far_child, std::max(p.plane_d2, diff * diff)});
    stack.push_back({near_child, p.plane_d2});
  }
  for (uint32_t slot = tree_size_; slot < ids_.size(); ++slot) offer(slot);
  for (const Keyed& k : std::move(best).Sorted()) out.push_back({k.slot, k.d2});
  return out;
}

std::vector<ScanContextIndex::Match> ScanContextIndex::RingKeyNeighbours(
    const ScanContext& query, size_t n, absl::FunctionRef<bool(NodeId)> keep) const {
  std::vector<Match> out;
  for (const auto& [slot, d2] : NearestSlots(query, n, keep)) {
    const double d = std::sqrt(static_cast<double>(d2));
    out.push_back({ids_[slot], d, 0.0, 0, d});
  }
  return out;
}

ScanContextIndex::Match ScanContextIndex::Rank(const ScanContext& query, uint32_t slot,
                                               double ring_key_distance) const {
  const ScanContextMatch m = MatchScanContexts(
      query, descriptors_[slot], options_.min_common_fraction, options_.search_radius);
  return {ids_[slot], m.distance, m.yaw_candidate_query_rad, m.shift, ring_key_distance};
}

namespace {
bool ByDistanceThenId(const ScanContextIndex::Match& a, const ScanContextIndex::Match& b) {
  return a.distance < b.distance || (a.distance == b.distance && a.id.value() < b.id.value());
}
}  // namespace

std::vector<ScanContextIndex::Match> ScanContextIndex::Query(
    const ScanContext& query, size_t k, absl::FunctionRef<bool(NodeId)> keep) const {
  std::vector<Match> out;
  for (const auto& [slot, d2] :
       NearestSlots(query, static_cast<size_t>(options_.num_candidates), keep)) {
    out.push_back(Rank(query, slot, std::sqrt(static_cast<double>(d2))));
  }
  std::sort(out.begin(), out.end(), ByDistanceThenId);
  if (out.size() > k) out.resize(k);
  return out;
}

std::vector<ScanContextIndex::Match> ScanContextIndex::BruteForceQuery(
    const ScanContext& query, size_t k, absl::FunctionRef<bool(NodeId)> keep) const {
  std::vector<Match> out;
  for (uint32_t slot = 0; slot < ids_.size(); ++slot) {
    if (!keep(ids_[slot])) continue;
    const float d2 = SquaredDistance(query.ring_key.data(),
                                     &keys_[static_cast<size_t>(slot) * key_dims_], key_dims_);
    out.push_back(Rank(query, slot, std::sqrt(static_cast<double>(d2))));
  }
  std::sort(out.begin(), out.end(), ByDistanceThenId);
  if (out.size() > k) out.resize(k);
  return out;
}

size_t ScanContextIndex::MemoryBytes() const {
  size_t bytes = ids_.capacity() * sizeof(NodeId) + keys_.capacity() * sizeof(float) +
                 order_.capacity() * sizeof(uint32_t) + tree_.capacity() * sizeof(TreeNode) +
                 descriptors_.capacity() * sizeof(ScanContext) +
                 id_set_.capacity() * (sizeof(NodeId) + 1);
  for (const ScanContext& d : descriptors_) {
    bytes += d.cells.capacity() * sizeof(float) + d.observed.capacity() +
             (d.column_norm.capacity() + d.ring_key.capacity() + d.sector_key.capacity()) *
                 sizeof(float);
  }
  return bytes;
}

}  // namespace loopmap
