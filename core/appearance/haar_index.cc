#include "core/appearance/haar_index.h"

#include <algorithm>
#include <bit>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <span>

#include "core/appearance/internal/haar_score.h"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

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

// A list turns dense above 1/kDenseRatio of the nodes and back to sparse
// below 1/kSparseRatio (hysteresis, so a list near the boundary does not
// flip-flop). Below kMinDenseNodes bitmaps are not worth their fixed cost.
// Measured break-even: a sparse posting costs about as much as 8-10 nodes of a
// bitmap, so bitmaps pay from a density of about 1/8.
constexpr size_t kDenseRatio = 8;
constexpr size_t kSparseRatio = 24;
// Bitmaps are kept a whole number of 4-byte words long so the accumulation
// can read 32 nodes' bits at once.
constexpr size_t kBitmapAlign = 4;
size_t BitmapBytes(size_t nodes) { return (nodes + 31) / 32 * kBitmapAlign; }
constexpr size_t kMinDenseNodes = 4096;

#if defined(__SSE2__)
// kByteMasks[b]: 8 uint16 lanes, lane i all ones iff bit i of b is set.
struct ByteMasks {
  alignas(16) uint16_t lanes[256][8];
  constexpr ByteMasks() : lanes() {
    for (int b = 0; b < 256; ++b) {
      for (int i = 0; i < 8; ++i) lanes[b][i] = ((b >> i) & 1) ? 0xffff : 0;
    }
  }
};
constexpr ByteMasks kByteMasks;
#endif

struct DenseTerm {
  const uint8_t* bits;
  uint16_t weight;
};

// matched[8g + i] += weight for every set bit i of bits[g], over all terms;
// `bytes` is a multiple of 4. The accumulators of 32 nodes stay in registers
// across all dense lists, so per list and 32 nodes the loop loads one word of
// bits, four masks and one weight vector.
void AccumulateDense(const std::vector<DenseTerm>& terms, size_t bytes, uint16_t* matched) {
#if defined(__SSE2__)
  struct alignas(16) Lanes {
    uint16_t lane[8];
  };
  std::vector<Lanes> weights(terms.size());
  for (size_t t = 0; t < terms.size(); ++t) std::fill_n(weights[t].lane, 8, terms[t].weight);
  const auto mask_of = [](uint32_t byte) {
    return _mm_load_si128(reinterpret_cast<const __m128i*>(kByteMasks.lanes[byte]));
  };
  for (size_t g = 0; g < bytes; g += 4) {
    auto* out = reinterpret_cast<__m128i*>(matched + 8 * g);
    __m128i acc0 = _mm_loadu_si128(out);
    __m128i acc1 = _mm_loadu_si128(out + 1);
    __m128i acc2 = _mm_loadu_si128(out + 2);
    __m128i acc3 = _mm_loadu_si128(out + 3);
    for (size_t t = 0; t < terms.size(); ++t) {
      uint32_t word;
      std::memcpy(&word, terms[t].bits + g, sizeof(word));
      if (word == 0) continue;
      const __m128i w = _mm_load_si128(reinterpret_cast<const __m128i*>(weights[t].lane));
      acc0 = _mm_add_epi16(acc0, _mm_and_si128(mask_of(word & 0xff), w));
      acc1 = _mm_add_epi16(acc1, _mm_and_si128(mask_of((word >> 8) & 0xff), w));
      acc2 = _mm_add_epi16(acc2, _mm_and_si128(mask_of((word >> 16) & 0xff), w));
      acc3 = _mm_add_epi16(acc3, _mm_and_si128(mask_of(word >> 24), w));
    }
    _mm_storeu_si128(out, acc0);
    _mm_storeu_si128(out + 1, acc1);
    _mm_storeu_si128(out + 2, acc2);
    _mm_storeu_si128(out + 3, acc3);
  }
#else
  for (const DenseTerm& t : terms) {
    for (size_t g = 0; g < bytes; ++g) {
      for (int i = 0; i < 8; ++i) matched[8 * g + i] += ((t.bits[g] >> i) & 1) ? t.weight : 0;
    }
  }
#endif
}

void AccumulateDense(const std::vector<DenseTerm>& terms, size_t bytes, uint32_t* matched) {
  for (const DenseTerm& t : terms) {
    for (size_t g = 0; g < bytes; ++g) {
      for (int i = 0; i < 8; ++i) matched[8 * g + i] += ((t.bits[g] >> i) & 1) ? t.weight : 0;
    }
  }
}

void CheckQuery(const HaarSignature& query) {
  if (absl::Status s = ValidateHaarSignature(query); !s.ok()) {
    Die("query signature is invalid: " + s.ToString());
  }
}

}  // namespace

HaarIndex::HaarIndex(HaarWeightSet weight_set)
    : weight_set_(weight_set), postings_(kNumLists), dense_of_list_(kNumLists, -1) {}

void HaarIndex::MakeDense(size_t list) {
  std::vector<uint8_t> bits(BitmapBytes(ids_.size()), 0);
  for (const uint32_t slot : postings_[list]) bits[slot / 8] |= uint8_t{1} << (slot % 8);
  std::vector<uint32_t>().swap(postings_[list]);  // Frees the memory.
  dense_of_list_[list] = static_cast<int32_t>(dense_bits_.size());
  dense_bits_.push_back(std::move(bits));
  list_of_dense_.push_back(static_cast<uint32_t>(list));
}

void HaarIndex::MakeSparse(size_t dense) {
  const uint32_t list = list_of_dense_[dense];
  std::vector<uint32_t>& slots = postings_[list];
  const std::vector<uint8_t>& bits = dense_bits_[dense];
  for (size_t g = 0; g < bits.size(); ++g) {
    for (int i = 0; i < 8; ++i) {
      if ((bits[g] >> i) & 1) slots.push_back(static_cast<uint32_t>(8 * g + i));
    }
  }
  dense_of_list_[list] = -1;
  // Move the last dense list into the hole.
  const size_t last = dense_bits_.size() - 1;
  if (dense != last) {
    dense_bits_[dense] = std::move(dense_bits_[last]);
    list_of_dense_[dense] = list_of_dense_[last];
    dense_of_list_[list_of_dense_[dense]] = static_cast<int32_t>(dense);
  }
  dense_bits_.pop_back();
  list_of_dense_.pop_back();
}

void HaarIndex::Rebalance() {
  const size_t n = ids_.size();
  for (size_t d = dense_bits_.size(); d-- > 0;) {
    size_t count = 0;
    for (const uint8_t byte : dense_bits_[d]) count += std::popcount(byte);
    if (count * kSparseRatio < n) MakeSparse(d);
  }
  for (size_t list = 0; list < postings_.size(); ++list) {
    if (dense_of_list_[list] < 0 && postings_[list].size() * kDenseRatio > n) MakeDense(list);
  }
}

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
  if (const size_t bytes = BitmapBytes(ids_.size());
      dense_bits_.size() > 0 && bytes != dense_bits_[0].size()) {
    for (std::vector<uint8_t>& bits : dense_bits_) bits.resize(bytes, 0);
  }
  average_y_.push_back(signature.average[kHaarY]);
  average_i_.push_back(signature.average[kHaarI]);
  average_q_.push_back(signature.average[kHaarQ]);
  for (int c = 0; c < HaarSignature::kNumChannels; ++c) {
    for (const int32_t k : signature.coefficients[c]) {
      coefficients_.push_back(static_cast<int16_t>(k));
      const size_t list = ListOf(c, k);
      if (const int32_t dense = dense_of_list_[list]; dense >= 0) {
        dense_bits_[dense][slot / 8] |= uint8_t{1} << (slot % 8);
      } else {
        postings_[list].push_back(slot);
      }
    }
    coefficient_end_.push_back(static_cast<uint32_t>(coefficients_.size()));
  }
  // Representations are re-decided each time the index doubles, which costs
  // O(1) amortised per Add and keeps every list within a factor ~3 of its
  // cheaper form.
  const size_t n = ids_.size();
  if (n >= kMinDenseNodes && (n & (n - 1)) == 0) Rebalance();
}

void HaarIndex::Truncate(size_t size) {
  if (size >= ids_.size()) return;
  for (size_t slot = ids_.size(); slot-- > size;) {
    const uint32_t begin = slot == 0 ? 0 : coefficient_end_[3 * slot - 1];
    size_t c = 0;
    for (uint32_t i = begin; i < coefficient_end_[3 * slot + 2]; ++i) {
      while (i >= coefficient_end_[3 * slot + c]) ++c;
      const size_t list = ListOf(static_cast<int>(c), coefficients_[i]);
      if (const int32_t dense = dense_of_list_[list]; dense >= 0) {
        dense_bits_[dense][slot / 8] &= static_cast<uint8_t>(~(uint8_t{1} << (slot % 8)));
      } else {
        postings_[list].pop_back();  // Slots are ascending: this one is last.
      }
    }
    id_set_.erase(ids_[slot]);
  }
  coefficients_.resize(size == 0 ? 0 : coefficient_end_[3 * size - 1]);
  coefficient_end_.resize(3 * size);
  ids_.resize(size);
  average_y_.resize(size);
  average_i_.resize(size);
  average_q_.resize(size);
  for (std::vector<uint8_t>& bits : dense_bits_) bits.resize(BitmapBytes(size), 0);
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
  struct Cursor {
    const uint32_t* next;
    const uint32_t* end;
    Acc weight;
  };
  std::vector<Cursor> cursors;
  std::vector<DenseTerm> dense_terms;
  for (int c = 0; c < HaarSignature::kNumChannels; ++c) {
    for (const int32_t coef : query.coefficients[c]) {
      const size_t list_index = ListOf(c, coef);
      const auto weight = static_cast<Acc>(centi[c][internal::BinOfIndex(coef)]);
      if (const int32_t dense = dense_of_list_[list_index]; dense >= 0) {
        // A single bin weight is at most 126 hundredths: uint16 is exact.
        dense_terms.push_back({dense_bits_[dense].data(), static_cast<uint16_t>(weight)});
        continue;
      }
      const std::vector<uint32_t>& list = postings_[list_index];
      if (!list.empty()) cursors.push_back({list.data(), list.data() + list.size(), weight});
    }
  }
  const size_t bitmap_bytes = BitmapBytes(n);
  std::vector<Acc> matched(8 * bitmap_bytes, 0);  // Padded to whole bitmap words.
  AccumulateDense(dense_terms, bitmap_bytes, matched.data());
  // Lists are sorted by slot, so each sweeps `matched` in address order.
  // (Tiling the sweep to keep `matched` in L1 was measured: the per-tile
  // binary searches cost more than the L2 traffic they save.)
  for (const Cursor& cursor : cursors) {
    const Acc w = cursor.weight;
    for (const uint32_t* p = cursor.next; p != cursor.end; ++p) matched[*p] += w;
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
