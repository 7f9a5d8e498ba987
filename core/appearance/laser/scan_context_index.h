// ScanContextIndex: the in-memory search index over the Scan Context
// descriptors of a map's laser keyframes (ALGORITHMS.md 5.1).
//
// A query runs in two stages:
//  1. candidates: the num_candidates nodes whose ring keys are nearest (L2)
//     to the query's, among nodes the caller keeps. The ring keys live in a
//     kd-tree (split on the widest dimension at the median, leaves of
//     kLeafSize) plus an unsorted tail of recent additions that is scanned
//     linearly; Add rebuilds the tree when the tail exceeds a quarter of the
//     tree (and 256 nodes), so a rebuild costs O(N log N) once per 25 % of
//     growth: amortised O(log N) per Add, and a query scans at most
//     max(256, N/4) tail keys linearly.
//     This stage is exact: it returns the same nodes as a linear scan of all
//     ring keys (ties by ascending NodeId).
//  2. re-ranking: the full Scan Context distance (MatchScanContexts, every
//     shift) of each candidate; the k best are returned.
// BruteForceQuery skips stage 1 and ranks every kept node by the full
// distance. Query equals BruteForceQuery whenever num_candidates >= the number
// of kept nodes; otherwise it is the usual Scan Context approximation.
//
// Results are ordered by ascending distance, then ascending NodeId.
//
// Thread-safety: const methods may run concurrently; Add needs exclusive
// access (build or add under the writer's lock and publish as
// shared_ptr<const ScanContextIndex>, like HaarIndex).
#ifndef LOOPMAP_CORE_APPEARANCE_LASER_SCAN_CONTEXT_INDEX_H_
#define LOOPMAP_CORE_APPEARANCE_LASER_SCAN_CONTEXT_INDEX_H_

#include <cstddef>
#include <cstdint>
#include <optional>
#include <utility>
#include <vector>

#include "absl/container/flat_hash_set.h"
#include "absl/functional/function_ref.h"
#include "absl/status/status.h"
#include "base/strong_id.h"
#include "core/appearance/laser/scan_context.h"

namespace loopmap {

struct ScanContextIndexOptions {
  // Default 25. Ring-key neighbours re-ranked by the full distance. The
  // authors use 10 with a 360-degree lidar; a 180-degree scanner's ring key
  // changes with heading (the unobserved half differs), so more candidates
  // are needed for the same recall (an assumption; 10 vs 25 not yet measured).
  // Cost: one full distance (every column shift of 20 x 60) per candidate;
  // bench/scan_context_bench's IndexedQuery against RingKeyOnly is the
  // re-ranking's share.
  int num_candidates = 25;
  // Default 0.5; see ScanContextOptions::min_common_fraction.
  double min_common_fraction = 0.5;
  // Unset (default): re-rank over every shift. Set, the full distance is
  // taken only at shifts within this many sectors of the sector-key
  // alignment (faster, less exact: the authors' SEARCH_RATIO 0.1 is radius 3
  // at 60 sectors).
  std::optional<int> search_radius;

  // INVALID_ARGUMENT unless num_candidates >= 1, 0 < min_common_fraction
  // <= 1, search_radius unset or >= 0.
  absl::Status Validate() const;
};

class ScanContextIndex {
 public:
  struct Match {
    NodeId id;
    double distance = 0.0;                 // Full Scan Context distance; lower = more similar.
    double yaw_candidate_query_rad = 0.0;  // Heading of the query in the node's frame.
    int shift = 0;
    double ring_key_distance = 0.0;  // L2 distance of the ring keys.

    friend bool operator==(const Match&, const Match&) = default;
  };

  // `options` must pass Validate() (programmer error otherwise, aborts).
  explicit ScanContextIndex(const ScanContextIndexOptions& options = {});

  // Adds node `id`. Preconditions (abort otherwise): id valid and new; the
  // descriptor's grid equals that of the first one added.
  void Add(NodeId id, ScanContext descriptor);

  size_t size() const { return ids_.size(); }
  const ScanContextIndexOptions& options() const { return options_; }

  // The k best kept nodes after the two stages above. `keep` is called at
  // most once per node and only for nodes that would enter the candidate
  // set; it must be pure.
  std::vector<Match> Query(const ScanContext& query, size_t k,
                           absl::FunctionRef<bool(NodeId)> keep) const;

  // Every kept node ranked by the full distance; O(N N_s^2 N_r).
  std::vector<Match> BruteForceQuery(const ScanContext& query, size_t k,
                                     absl::FunctionRef<bool(NodeId)> keep) const;

  // Stage 1 alone: the n kept nodes nearest by ring key, ascending by
  // (ring-key distance, id); `distance` fields hold the ring-key distance.
  std::vector<Match> RingKeyNeighbours(const ScanContext& query, size_t n,
                                       absl::FunctionRef<bool(NodeId)> keep) const;

  // Heap bytes held (capacities), for sizing reports.
  size_t MemoryBytes() const;

 private:
  static constexpr int kLeafSize = 16;

  struct TreeNode {
    int32_t begin = 0, end = 0;  // Range in order_ (leaves) or of the subtree.
    int32_t left = -1, right = -1;
    int32_t dim = -1;  // -1 for a leaf.
    float split = 0.f;
  };

  // Stage 1 as (slot, squared ring-key distance), ascending.
  std::vector<std::pair<uint32_t, float>> NearestSlots(const ScanContext& query, size_t n,
                                                       absl::FunctionRef<bool(NodeId)> keep) const;
  void Rebuild();
  int32_t BuildNode(int32_t begin, int32_t end);
  Match Rank(const ScanContext& query, uint32_t slot, double ring_key_distance) const;

  ScanContextIndexOptions options_;
  int key_dims_ = 0;
  std::vector<NodeId> ids_;               // By slot.
  std::vector<ScanContext> descriptors_;  // By slot.
  std::vector<float> keys_;               // slot * key_dims_ + r.
  std::vector<uint32_t> order_;           // Slots in tree order.
  std::vector<TreeNode> tree_;            // tree_[0] is the root.
  uint32_t tree_size_ = 0;                // Slots [0, tree_size_) are in the tree.
  absl::flat_hash_set<NodeId> id_set_;
};

}  // namespace loopmap

#endif  // LOOPMAP_CORE_APPEARANCE_LASER_SCAN_CONTEXT_INDEX_H_
