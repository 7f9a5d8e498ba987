// BayesLoopFilter: the probabilistic framework of Lui & Jarvis §5.1, a
// discrete Bayes filter over "the robot is at a new place" and "the robot
// is at known node i", after Angeli, Filliat, Doncieux & Meyer (2008),
// "Fast and incremental method for loop-closure detection using bags of
// visual words". One filter per robot, stepped once per keyframe.
//
//  Prediction. From "new place": stay with p = new_place_stay, else a loop
//  with any eligible node (spread evenly). From "at node j": back to "new
//  place" with p = loop_to_new; otherwise at j or one of its graph
//  neighbours (stay_at_node at j, the rest split over the neighbours): a
//  robot that was at j is at j or next to it now.
//  Update. Likelihoods from the retrieval scores s_c of the candidates
//  (higher = more similar), with mean mu and standard deviation sigma over
//  every eligible node (those not retrieved scoring 0, as in an inverted
//  index): L(c) = (s_c - sigma) / mu when s_c >= mu + sigma, else 1; every
//  other node 1; L(new place) = mu / sigma + 1 (Angeli's rule).
// The belief is sparse: the mass of "a loop somewhere" stays a single
// number spread evenly over the eligible nodes until a node is scored, so a
// step costs O(candidates + nodes holding mass), not O(map).
//
// The filter proposes at most one candidate (the node with the largest
// posterior, if it and its neighbours hold more than accept_posterior); it
// then passes the same validations as the rank-based framework's candidates. Not thread-safe; a value type
// (copied with the robot's state into a restoration point).
#ifndef LOOPMAP_CORE_DETECTION_BAYES_LOOP_FILTER_H_
#define LOOPMAP_CORE_DETECTION_BAYES_LOOP_FILTER_H_

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "absl/functional/function_ref.h"
#include "absl/status/status.h"
#include "base/strong_id.h"

namespace loopmap {

struct BayesFilterOptions {
  double new_place_stay = 0.9;    // p(new place now | new place before), Angeli: 0.9.
  double loop_to_new = 0.1;       // p(new place now | at a node before), Angeli: 0.1.
  double stay_at_node = 0.5;      // Of the loop mass at j, the share that stays at j.
  double accept_posterior = 0.8;  // A node is proposed above this posterior.
  double prune_below = 1e-6;      // Sparse mass below this returns to "somewhere".

  absl::Status Validate() const;
};

struct ScoredNode {
  NodeId node;
  double score = 0.0;  // Higher = more similar.
};

struct LoopHypothesis {
  NodeId node;
  double posterior = 0.0;
  // The posterior of the node and its graph neighbours together: the
  // transition spreads belief to neighbours, so a place the robot is surely
  // at holds its belief over a few consecutive nodes (the decision uses this).
  double neighbourhood = 0.0;
};

class BayesLoopFilter {
 public:
  explicit BayesLoopFilter(BayesFilterOptions options = {}) : options_(options) {}

  // One keyframe. `candidates` are the retrieved nodes with their scores;
  // `eligible` is how many known nodes could be a loop now (the spread of
  // "somewhere"); `neighbours(i)` lists i's graph neighbours.
  void Step(std::span<const ScoredNode> candidates, int64_t eligible,
            absl::FunctionRef<std::vector<NodeId>(NodeId)> neighbours);

  // The most probable known node, if the belief in it and its neighbours is
  // above accept_posterior.
  std::optional<LoopHypothesis> Proposal() const;
  // The most probable known node whatever its posterior (for curves).
  std::optional<LoopHypothesis> Best() const;
  double new_place() const { return new_place_; }
  double somewhere() const { return somewhere_; }
  // The posterior of node i.
  double posterior(NodeId node) const;
  // Back to "new place" with certainty (a robot's first keyframe, or a map
  // restored past its belief).
  void Reset();

 private:
  BayesFilterOptions options_;
  double new_place_ = 1.0;
  double somewhere_ = 0.0;  // Spread evenly over the eligible nodes.
  int64_t eligible_ = 0;
  absl::flat_hash_map<NodeId, double> at_;  // Mass held by single nodes.
  std::optional<LoopHypothesis> best_;      // Found at the end of Step.
};

}  // namespace loopmap

#endif  // LOOPMAP_CORE_DETECTION_BAYES_LOOP_FILTER_H_
