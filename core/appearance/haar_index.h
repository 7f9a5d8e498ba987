// HaarIndex: the in-memory search index over the Haar signatures of a map's
// nodes (ALGORITHMS.md 1.5). For a query signature it returns the k nodes with
// the lowest (best) HaarScore, using one inverted list per (channel, sign,
// coefficient) so that a query touches only the nodes sharing a coefficient
// with it, plus one O(N) pass for the DC term.
//
// Guarantees:
//  - Query returns exactly what BruteForceQuery returns, which is exactly
//    HaarScore(query, signature of each node) ranked; the two halves of the
//    score are computed by the same code in both (integer hundredths for the
//    coefficients, one shared double expression for the DC), so scores and
//    ties are bit-identical, not merely close.
//  - Results are ordered by ascending score, ties by ascending NodeId, so they
//    do not depend on insertion order.
//
// Costs: a query walks only the lists of its 3m coefficients (plus the O(N)
// DC pass), where BruteForceQuery scores every node; bench/haar_query_bench
// measures both at 1k, 10k and 100k nodes, in the same run. Add is O(3m)
// amortised. Memory per node is its postings (uint32 entries or bitmap
// bits), the int16 signature kept for BruteForceQuery, DC means, id,
// duplicate-id set and vector growth slack (the bench reports
// bytes_per_node), plus a fixed set of list headers. Nodes are
// only appended, except that Truncate drops the newest ones when a
// restoration rewinds the map; a rebuilt index (from persisted signatures)
// replaces an old one.
//
// Thread-safety: const methods (Query, BruteForceQuery, size) are safe to call
// concurrently with each other. Add needs exclusive access: no other call may
// run at the same time. A writer typically builds a new index, or adds under
// its own lock, and publishes it to readers as shared_ptr<const HaarIndex>.
#ifndef LOOPMAP_CORE_APPEARANCE_HAAR_INDEX_H_
#define LOOPMAP_CORE_APPEARANCE_HAAR_INDEX_H_

#include <cstddef>
#include <cstdint>
#include <vector>

#include "absl/container/flat_hash_set.h"
#include "absl/functional/function_ref.h"
#include "base/strong_id.h"
#include "core/appearance/haar_signature.h"

namespace loopmap {

class HaarIndex {
 public:
  struct ScoredNode {
    NodeId id;
    double score = 0.0;  // HaarScore(query, node); lower = more similar.

    friend bool operator==(const ScoredNode&, const ScoredNode&) = default;
  };

  // All scores use `weight_set` (the paper's kScanned table by default).
  explicit HaarIndex(HaarWeightSet weight_set = HaarWeightSet::kScanned);

  HaarIndex(const HaarIndex&) = default;
  HaarIndex& operator=(const HaarIndex&) = default;
  HaarIndex(HaarIndex&&) = default;
  HaarIndex& operator=(HaarIndex&&) = default;

  // Adds node `id` with `signature`. Ids need not be dense or ordered.
  // Preconditions (programmer errors; they abort with a message): id is valid
  // and not already in the index, the signature passes ValidateHaarSignature,
  // and the index holds fewer than 2^32 - 1 nodes.
  void Add(NodeId id, const HaarSignature& signature);

  size_t size() const { return ids_.size(); }
  HaarWeightSet weight_set() const { return weight_set_; }

  // Removes the nodes added after the first `size` (a restoration rewinds the
  // map, and replayed panoramas may sign differently: their signature depends
  // on the estimated heading). O(removed nodes * 3m): every removed posting is
  // at the back of its list, because slots are appended in order. Afterwards
  // the index answers exactly as if those nodes had never been added.
  void Truncate(size_t size);

  // The min(k, #kept) nodes with the lowest HaarScore(query, node) among those
  // for which keep(id) is true, ascending by score then id. `keep` must be a
  // pure predicate: it is called at most once per node, only for nodes that
  // would enter the current top k, in no particular order. `query` must pass
  // ValidateHaarSignature (programmer error otherwise, aborts).
  std::vector<ScoredNode> Query(const HaarSignature& query, size_t k,
                                absl::FunctionRef<bool(NodeId)> keep) const;

  // Same contract and exactly the same result as Query, computed by scoring
  // every node with HaarScore. The reference for tests and the baseline for
  // benchmarks; O(N * 3m).
  std::vector<ScoredNode> BruteForceQuery(const HaarSignature& query, size_t k,
                                          absl::FunctionRef<bool(NodeId)> keep) const;

  // Heap bytes held by the index (capacities, not sizes), for sizing reports.
  size_t MemoryBytes() const;

  // Lists currently stored as bitmaps (see below); for tests and benchmarks.
  size_t DenseListCount() const { return dense_bits_.size(); }

 private:
  static constexpr int kNumLists =
      HaarSignature::kNumChannels * 2 * HaarSignature::kNumCoefficients;

  static size_t ListOf(int channel, int32_t signed_index);

  void MakeDense(size_t list);
  void MakeSparse(size_t dense);
  // Re-decides every dense list's representation; run as the index doubles.
  void Rebalance();

  template <typename Acc>
  std::vector<ScoredNode> QueryWith(const HaarSignature& query, size_t k,
                                    absl::FunctionRef<bool(NodeId)> keep) const;

  HaarWeightSet weight_set_;

  // Per node, by insertion slot (slot = position in these arrays). Structure
  // of arrays so the O(N) DC pass streams three contiguous double arrays.
  std::vector<NodeId> ids_;
  std::vector<double> average_y_;
  std::vector<double> average_i_;
  std::vector<double> average_q_;
  // The nodes' signed coefficient indices back to back (slot-major, then Y, I,
  // Q), with coefficient_end_[3 * slot + c] the end of (slot, c). int16 fits
  // |index| <= 16383 and halves the footprint; only BruteForceQuery reads them.
  std::vector<int16_t> coefficients_;
  std::vector<uint32_t> coefficient_end_;

  // Each (channel, sign, coefficient) list is stored one of two ways. Sparse:
  // postings_[list] holds the slots, ascending, so the accumulation sweeps the
  // score array in address order. Dense: once a list holds more than 1/6 of
  // all nodes (coarse coefficients of one building do), it becomes a bitmap,
  // dense_bits_[dense_of_list_[list]], bit s of byte s/8 for slot s; a query
  // then adds its weight to 8 nodes per SIMD step instead of one node per
  // posting, and the bitmap (1 bit/node) is smaller than the postings (32
  // bits/posting) it replaces. Every bitmap is 4 * ceil(size()/32) bytes long.
  std::vector<std::vector<uint32_t>> postings_;
  std::vector<int32_t> dense_of_list_;  // kNumLists entries; -1 = sparse.
  std::vector<std::vector<uint8_t>> dense_bits_;
  std::vector<uint32_t> list_of_dense_;  // Inverse of dense_of_list_.

  // Only to reject duplicate ids in Add.
  absl::flat_hash_set<NodeId> id_set_;
};

}  // namespace loopmap

#endif  // LOOPMAP_CORE_APPEARANCE_HAAR_INDEX_H_
