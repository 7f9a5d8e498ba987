#include "core/appearance/haar_index.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <span>

#include "core/appearance/internal/haar_score.h"

namespace loopmap {
namespace {

using ScoredNode = HaarIndex::ScoredNode;

[[noreturn]] void Die(const std::string& message) {
  std::fprintf(stderr, "loopmap: HaarIndex: %s\n", message.c_str());
  std::abort();
}

// (score, id) lexicographic: the total order every query ranks by.
bool Better(double score_a, NodeId id_a, double score_b, NodeId id_b) {
  return score_a < score_b || (score_a == score_b && id_a < id_b);
}

// Bounded max-heap of the best k seen so far. Shared by Query and
// BruteForceQuery so both select identically.
class TopK {
 public:
  TopK(size_t k, size_t n, absl::FunctionRef<bool(NodeId)> keep) : k_(k), keep_(keep) {
    heap_.reserve(std::min(k, n));
  }

  void Offer(double score, NodeId id) {
    if (heap_.size() == k_) {
      const ScoredNode& worst = heap_.front();
      if (!Better(score, id, worst.score, worst.id)) return;
    }
    // Only now, for a node that would enter the top k, is the (possibly
    // costly) filter consulted.
    if (!keep_(id)) return;
    if (heap_.size() == k_) {
      std::pop_heap(heap_.begin(), heap_.end(), Less);
      heap_.back() = {id, score};
    } else {
      heap_.push_back({id, score});
    }
    std::push_heap(heap_.begin(), heap_.end(), Less);
  }

  std::vector<ScoredNode> Take() && {
    std::sort_heap(heap_.begin(), heap_.end(), Less);
    return std::move(heap_);
  }

 private:
  static bool Less(const ScoredNode& a, const ScoredNode& b) {
    return Better(a.score, a.id, b.score, b.id);
  }

  const size_t k_;
  absl::FunctionRef<bool(NodeId)> keep_;
  std::vector<ScoredNode> heap_;
};

void CheckQuery(const HaarSignature& query) {
  if (absl::Status s = ValidateHaarSignature(query); !s.ok()) {
    Die("query signature is invalid: " + s.ToString());
  }
}

}  // namespace

HaarIndex::HaarIndex(HaarWeightSet weight_set) : weight_set_(weight_set), postings_(kNumLists) {}

size_t HaarIndex::ListOf(int channel, int32_t signed_index) {
  const int sign = signed_index < 0 ? 1 : 0;
  const int32_t k = signed_index < 0 ? -signed_index : signed_index;
  return (static_cast<size_t>(channel) * 2 + sign) * HaarSignature::kNumCoefficients + k;
}

void HaarIndex::Add(NodeId id, const HaarSignature& signature) {
  if (!id.valid()) Die("Add called with an invalid NodeId");
  if (absl::Status s = ValidateHaarSignature(signature); !s.ok()) {
    Die("node " + std::to_string(id.value()) + " has an invalid signature: " + s.ToString());
  }
  if (ids_.size() >= std::numeric_limits<uint32_t>::max()) Die("index is full (2^32 - 1 nodes)");
  if (!id_set_.insert(id).second) {
    Die("node " + std::to_string(id.value()) + " was already added");
  }
  const auto slot = static_cast<uint32_t>(ids_.size());
  ids_.push_back(id);
  average_y_.push_back(signature.average[kHaarY]);
  average_i_.push_back(signature.average[kHaarI]);
  average_q_.push_back(signature.average[kHaarQ]);
  for (int c = 0; c < HaarSignature::kNumChannels; ++c) {
    for (const int32_t k : signature.coefficients[c]) {
      coefficients_.push_back(static_cast<int16_t>(k));
      postings_[ListOf(c, k)].push_back(slot);
    }
    coefficient_end_.push_back(static_cast<uint32_t>(coefficients_.size()));
  }
}

std::vector<ScoredNode> HaarIndex::Query(const HaarSignature& query, size_t k,
                                         absl::FunctionRef<bool(NodeId)> keep) const {
  CheckQuery(query);
  // The narrowest accumulator that cannot overflow: uint16 halves the bytes the
  // scattered increments touch, and covers every query up to m ~ 170.
  const int64_t total = internal::TotalCentiWeight(internal::CentiWeights(weight_set_), query);
  if (total <= std::numeric_limits<uint16_t>::max()) return QueryWith<uint16_t>(query, k, keep);
  return QueryWith<uint32_t>(query, k, keep);
}

template <typename Acc>
std::vector<ScoredNode> HaarIndex::QueryWith(const HaarSignature& query, size_t k,
                                             absl::FunctionRef<bool(NodeId)> keep) const {
  const size_t n = ids_.size();
  if (k == 0 || n == 0) return {};
  const auto& centi = internal::CentiWeights(weight_set_);

  // matched[slot]: hundredths of weight the node shares with the query.
  std::vector<Acc> matched(n, 0);
  for (int c = 0; c < HaarSignature::kNumChannels; ++c) {
    for (const int32_t coef : query.coefficients[c]) {
      const Acc w = static_cast<Acc>(centi[c][internal::BinOfIndex(coef)]);
      for (const uint32_t slot : postings_[ListOf(c, coef)]) matched[slot] += w;
    }
  }

  // DC pass and selection in blocks, so the (vectorisable) score loop writes a
  // small buffer that stays in L1 while the selection loop reads it.
  const internal::DcWeights w = internal::DcWeightsOf(weight_set_);
  const double q_y = query.average[kHaarY], q_i = query.average[kHaarI],
               q_q = query.average[kHaarQ];
  TopK top(k, n, keep);
  constexpr size_t kBlock = 1024;
  double scores[kBlock];
  for (size_t begin = 0; begin < n; begin += kBlock) {
    const size_t len = std::min(kBlock, n - begin);
    const double* y = average_y_.data() + begin;
    const double* i = average_i_.data() + begin;
    const double* q = average_q_.data() + begin;
    const Acc* m = matched.data() + begin;
    for (size_t s = 0; s < len; ++s) {
      scores[s] =
          internal::CombineScore(internal::DcTerm(w, q_y, q_i, q_q, y[s], i[s], q[s]), m[s]);
    }
    for (size_t s = 0; s < len; ++s) top.Offer(scores[s], ids_[begin + s]);
  }
  return std::move(top).Take();
}

std::vector<ScoredNode> HaarIndex::BruteForceQuery(const HaarSignature& query, size_t k,
                                                   absl::FunctionRef<bool(NodeId)> keep) const {
  CheckQuery(query);
  const size_t n = ids_.size();
  if (k == 0 || n == 0) return {};
  const auto& centi = internal::CentiWeights(weight_set_);
  const internal::DcWeights w = internal::DcWeightsOf(weight_set_);
  TopK top(k, n, keep);
  uint32_t begin = 0;
  for (size_t slot = 0; slot < n; ++slot) {
    // Exactly HaarScore(query, signature of slot), read from the flat store.
    const double dc =
        internal::DcTerm(w, query.average[kHaarY], query.average[kHaarI], query.average[kHaarQ],
                         average_y_[slot], average_i_[slot], average_q_[slot]);
    int64_t matched = 0;
    for (int c = 0; c < HaarSignature::kNumChannels; ++c) {
      const uint32_t end = coefficient_end_[3 * slot + c];
      matched += internal::MatchedCentiWeight<int16_t>(
          centi[c], query.coefficients[c],
          std::span<const int16_t>(coefficients_.data() + begin, end - begin));
      begin = end;
    }
    top.Offer(internal::CombineScore(dc, matched), ids_[slot]);
  }
  return std::move(top).Take();
}

size_t HaarIndex::MemoryBytes() const {
  size_t bytes =
      ids_.capacity() * sizeof(NodeId) +
      (average_y_.capacity() + average_i_.capacity() + average_q_.capacity()) * sizeof(double) +
      coefficients_.capacity() * sizeof(int16_t) + coefficient_end_.capacity() * sizeof(uint32_t) +
      postings_.capacity() * sizeof(std::vector<uint32_t>);
  for (const auto& list : postings_) bytes += list.capacity() * sizeof(uint32_t);
  // flat_hash_set: one slot plus one control byte per bucket.
  bytes += id_set_.capacity() * (sizeof(NodeId) + 1);
  return bytes;
}

}  // namespace loopmap
