#include "core/detection/bayes_loop_filter.h"

#include <algorithm>
#include <cmath>

namespace loopmap {

absl::Status BayesFilterOptions::Validate() const {
  auto probability = [](double p) { return p >= 0 && p <= 1; };
  if (!probability(new_place_stay) || !probability(loop_to_new) || !probability(stay_at_node) ||
      !probability(accept_posterior) || !(prune_below >= 0 && prune_below < 1)) {
    return absl::InvalidArgumentError(
        "bayes filter: new_place_stay, loop_to_new, stay_at_node and accept_posterior must be "
        "probabilities, prune_below in [0, 1)");
  }
  return absl::OkStatus();
}

void BayesLoopFilter::Reset() {
  new_place_ = 1.0;
  somewhere_ = 0.0;
  eligible_ = 0;
  at_.clear();
  best_.reset();
}

void BayesLoopFilter::Step(std::span<const ScoredNode> candidates, int64_t eligible,
                           absl::FunctionRef<std::vector<NodeId>(NodeId)> neighbours) {
  // Prediction.
  double at_total = 0.0;
  for (const auto& [node, p] : at_) at_total += p;
  const double loop_before = somewhere_ + at_total;
  const double new_place =
      options_.new_place_stay * new_place_ + options_.loop_to_new * loop_before;
  double somewhere =
      (1 - options_.new_place_stay) * new_place_ + (1 - options_.loop_to_new) * somewhere_;
  absl::flat_hash_map<NodeId, double> at;
  for (const auto& [node, p] : at_) {
    const double kept = (1 - options_.loop_to_new) * p;
    const std::vector<NodeId> next = neighbours(node);
    if (next.empty()) {
      at[node] += kept;
      continue;
    }
    at[node] += options_.stay_at_node * kept;
    const double share = (1 - options_.stay_at_node) * kept / static_cast<double>(next.size());
    for (NodeId n : next) at[n] += share;
  }
  eligible_ = std::max<int64_t>(eligible, 1);
  if (eligible <= 0) {
    // Nothing can be revisited yet: all loop mass is "new place".
    new_place_ = 1.0;
    somewhere_ = 0.0;
    at_.clear();
    best_.reset();
    return;
  }

  // Update. Only retrieved candidates are scored; the rest keep likelihood 1.
  // mu and sigma over every eligible node, the unretrieved ones scoring 0
  // (an inverted index only scores nodes sharing a word with the query).
  const double n = static_cast<double>(std::max<int64_t>(eligible_, candidates.size()));
  double sum = 0.0, sum2 = 0.0;
  for (const ScoredNode& c : candidates) {
    sum += c.score;
    sum2 += c.score * c.score;
  }
  const double mu = sum / n;
  const double sigma = std::sqrt(std::max(sum2 / n - mu * mu, 0.0));
  double l_new = 1.0;
  if (sigma > 0 && mu > 0) l_new = mu / sigma + 1.0;
  for (const ScoredNode& c : candidates) {
    if (!at.contains(c.node)) {
      // Its share of "somewhere" becomes its own.
      const double share = somewhere / static_cast<double>(eligible_);
      at[c.node] = share;
      somewhere -= share;
    }
    double l = 1.0;
    if (sigma > 0 && mu > 0 && c.score >= mu + sigma) l = (c.score - sigma) / mu;
    at[c.node] *= l;
  }
  double total = new_place * l_new + std::max(somewhere, 0.0);
  for (const auto& [node, p] : at) total += p;
  new_place_ = new_place * l_new / total;
  somewhere_ = std::max(somewhere, 0.0) / total;
  at_.clear();
  for (const auto& [node, p] : at) {
    const double q = p / total;
    if (q < options_.prune_below) {
      somewhere_ += q;
    } else {
      at_[node] = q;
    }
  }
  best_.reset();
  for (const auto& [node, p] : at_) {
    if (!best_ || p > best_->posterior || (p == best_->posterior && node < best_->node)) {
      best_ = LoopHypothesis{node, p, p};
    }
  }
  if (best_) {
    for (NodeId n : neighbours(best_->node)) best_->neighbourhood += posterior(n);
  }
}

std::optional<LoopHypothesis> BayesLoopFilter::Best() const { return best_; }

std::optional<LoopHypothesis> BayesLoopFilter::Proposal() const {
  if (best_ && best_->neighbourhood > options_.accept_posterior) return best_;
  return std::nullopt;
}

double BayesLoopFilter::posterior(NodeId node) const {
  auto it = at_.find(node);
  return (it == at_.end() ? 0.0 : it->second) +
         (eligible_ > 0 ? somewhere_ / static_cast<double>(eligible_) : 0.0);
}

}  // namespace loopmap
