// BowIndex: the inverted index word -> (node, weight) over the bags of words
// of a map's nodes, with tf-idf weighting whose idf follows the map as nodes
// arrive, and normalised scores (higher = more similar).
//
// Weights: w(node, word) = tf * idf(word), tf = count / total count of the
// bag, idf = log((N + 1) / df(word)), N the nodes and df the nodes holding the
// word at the last idf refresh; then normalised to unit L1 (kL1) or L2 (kL2)
// norm. Score: kL1 is DBoW2's 1 - |v - w|_1 / 2 = sum over shared words of
// min(v, w), in [0, 1]; kL2 is the cosine sum v * w, in [0, 1].
// idf refresh: every Add while the index holds fewer than
// `refresh_every_add_below` nodes, then whenever it has grown by
// `refresh_growth` since the last refresh (amortised O(bag) per Add). Between
// refreshes a new node is weighted with the current table (a word new since
// the refresh gets the idf of a word held by one node).
//
// Guarantees:
//  - Query returns exactly what BruteForceQuery returns (same stored float
//    weights, each node's terms summed in ascending word order in double by
//    both, FMA contraction disabled): bit-identical scores and ties.
//  - Results: nodes sharing at least one word with the query (score > 0) for
//    which keep(id) holds, descending score, ties by ascending NodeId.
//
// Thread-safety: const methods are safe concurrently; Add needs exclusive
// access (single writer; publish as shared_ptr<const BowIndex>).
#ifndef LOOPMAP_CORE_APPEARANCE_BOW_BOW_INDEX_H_
#define LOOPMAP_CORE_APPEARANCE_BOW_BOW_INDEX_H_

#include <cstddef>
#include <cstdint>
#include <vector>

#include "absl/container/flat_hash_set.h"
#include "absl/functional/function_ref.h"
#include "absl/status/status.h"
#include "base/strong_id.h"
#include "core/appearance/bow/bow_bag.h"

namespace loopmap {

enum class BowScoring : uint8_t { kL1 = 1, kL2 = 2 };

struct BowIndexOptions {
  // Default kL1 (DBoW2's default; robust to a few heavy words). kL2 is the
  // cosine; it rewards repeated words more.
  BowScoring scoring = BowScoring::kL1;
  // Default 256. Below this many nodes idf is refreshed on every Add, where
  // it changes fastest and costs least.
  size_t refresh_every_add_below = 256;
  // Default 1.1. Beyond that, refresh when the node count has grown by this
  // factor. Smaller = fresher idf at more re-weighting cost. Must be > 1.
  double refresh_growth = 1.1;
  absl::Status Validate() const;
};

class BowIndex {
 public:
  struct ScoredNode {
    NodeId id;
    double score = 0.0;  // Higher = more similar, in [0, 1].
    friend bool operator==(const ScoredNode&, const ScoredNode&) = default;
  };

  // `options` must pass Validate (programmer error otherwise; aborts).
  explicit BowIndex(BowIndexOptions options = {});

  // Adds node `id` with `bag`. Preconditions (abort): id valid and new, bag
  // passes ValidateBowBag. An empty bag is stored and never returned.
  void Add(NodeId id, const BowBag& bag);

  size_t size() const { return ids_.size(); }
  // Idf refreshes so far (for tests and benchmarks).
  size_t refresh_count() const { return refresh_count_; }

  // The min(k, #eligible) best nodes; `keep` is called at most once per node
  // with score > 0. `query` must pass ValidateBowBag (aborts otherwise).
  std::vector<ScoredNode> Query(const BowBag& query, size_t k,
                                absl::FunctionRef<bool(NodeId)> keep) const;
  // Same contract and result, by scoring every node's bag; O(sum of bags).
  std::vector<ScoredNode> BruteForceQuery(const BowBag& query, size_t k,
                                          absl::FunctionRef<bool(NodeId)> keep) const;

  // Heap bytes held (capacities), for sizing reports.
  size_t MemoryBytes() const;

 private:
  struct Posting {
    uint32_t slot;
    float weight;
  };
  struct QueryTerm {
    BowWordId word;
    double weight;
  };

  double Idf(BowWordId word) const;
  std::vector<float> WeightsOf(const BowBag& bag) const;
  std::vector<QueryTerm> QueryTerms(const BowBag& query) const;
  double Term(double q, double d) const;
  void Refresh();
  std::vector<ScoredNode> Rank(const std::vector<double>& scores,
                               const std::vector<uint32_t>& slots, size_t k,
                               absl::FunctionRef<bool(NodeId)> keep) const;

  BowIndexOptions options_;
  std::vector<NodeId> ids_;                     // By slot.
  std::vector<BowBag> bags_;                    // By slot; re-weighted at refresh.
  std::vector<std::vector<float>> weights_;     // By slot, aligned with bag entries.
  std::vector<uint32_t> df_;                    // By word: nodes holding it now.
  std::vector<double> idf_;                     // By word: table of the last refresh.
  double idf_unseen_ = 0.0;                     // For words not in idf_ or df 0 then.
  std::vector<std::vector<Posting>> postings_;  // By word, ascending slot.
  size_t next_refresh_ = 0;
  size_t refresh_count_ = 0;
  absl::flat_hash_set<NodeId> id_set_;
};

}  // namespace loopmap

#endif  // LOOPMAP_CORE_APPEARANCE_BOW_BOW_INDEX_H_
