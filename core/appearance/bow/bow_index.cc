#include "core/appearance/bow/bow_index.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "absl/strings/str_format.h"

namespace loopmap {
namespace {

// Programmer errors abort with a message (abseil 20220623 has no CHECK).
void Require(bool ok, const char* what, int64_t id = -1) {
  if (ok) return;
  std::fprintf(stderr, "BowIndex: %s (node %lld)\n", what, static_cast<long long>(id));
  std::abort();
}

}  // namespace

absl::Status BowIndexOptions::Validate() const {
  if (scoring != BowScoring::kL1 && scoring != BowScoring::kL2) {
    return absl::InvalidArgumentError("BowIndexOptions.scoring is not a known enumerator");
  }
  if (!(refresh_growth > 1.0) || !std::isfinite(refresh_growth)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("BowIndexOptions.refresh_growth must be > 1, got %g", refresh_growth));
  }
  return absl::OkStatus();
}

BowIndex::BowIndex(BowIndexOptions options) : options_(options) {
  Require(options_.Validate().ok(), "invalid BowIndexOptions");
  idf_unseen_ = std::log(2.0);
}

double BowIndex::Idf(BowWordId word) const {
  if (word < idf_.size() && idf_[word] > 0.0) return idf_[word];
  return idf_unseen_;
}

std::vector<float> BowIndex::WeightsOf(const BowBag& bag) const {
  double total = 0.0;
  for (const BowBag::Entry& e : bag.entries) total += e.count;
  std::vector<double> raw(bag.entries.size());
  double norm = 0.0;
  for (size_t i = 0; i < raw.size(); ++i) {
    raw[i] = (bag.entries[i].count / total) * Idf(bag.entries[i].word);
    norm += options_.scoring == BowScoring::kL1 ? raw[i] : raw[i] * raw[i];
  }
  if (options_.scoring == BowScoring::kL2) norm = std::sqrt(norm);
  std::vector<float> weights(raw.size());
  for (size_t i = 0; i < raw.size(); ++i) weights[i] = static_cast<float>(raw[i] / norm);
  return weights;
}

std::vector<BowIndex::QueryTerm> BowIndex::QueryTerms(const BowBag& query) const {
  const std::vector<float> w = WeightsOf(query);
  std::vector<QueryTerm> terms(w.size());
  for (size_t i = 0; i < w.size(); ++i) terms[i] = {query.entries[i].word, w[i]};
  return terms;
}

double BowIndex::Term(double q, double d) const {
  return options_.scoring == BowScoring::kL1 ? std::min(q, d) : q * d;
}

void BowIndex::Add(NodeId id, const BowBag& bag) {
  Require(id.valid(), "Add: invalid node id", id.value());
  Require(id_set_.insert(id).second, "Add: node already present", id.value());
  Require(ValidateBowBag(bag).ok(), "Add: invalid bag", id.value());
  Require(ids_.size() < size_t{0xFFFFFFFFu}, "Add: index full", id.value());
  const uint32_t slot = static_cast<uint32_t>(ids_.size());
  ids_.push_back(id);
  bags_.push_back(bag);
  if (!bag.entries.empty() && bag.entries.back().word >= df_.size()) {
    df_.resize(size_t{bag.entries.back().word} + 1, 0);
    postings_.resize(df_.size());
  }
  for (const BowBag::Entry& e : bag.entries) ++df_[e.word];
  if (ids_.size() < options_.refresh_every_add_below || ids_.size() >= next_refresh_) {
    Refresh();  // Re-weights every node, this one included.
    return;
  }
  weights_.push_back(WeightsOf(bag));
  for (size_t i = 0; i < bag.entries.size(); ++i) {
    postings_[bag.entries[i].word].push_back({slot, weights_.back()[i]});
  }
}

void BowIndex::Refresh() {
  const double n = static_cast<double>(ids_.size());
  idf_.assign(df_.size(), 0.0);
  for (size_t w = 0; w < df_.size(); ++w) {
    if (df_[w] > 0) idf_[w] = std::log((n + 1.0) / df_[w]);
  }
  idf_unseen_ = std::log(n + 1.0);
  for (auto& list : postings_) list.clear();
  weights_.resize(bags_.size());
  for (uint32_t slot = 0; slot < bags_.size(); ++slot) {
    weights_[slot] = WeightsOf(bags_[slot]);
    for (size_t i = 0; i < bags_[slot].entries.size(); ++i) {
      postings_[bags_[slot].entries[i].word].push_back({slot, weights_[slot][i]});
    }
  }
  ++refresh_count_;
  next_refresh_ = static_cast<size_t>(std::ceil(n * options_.refresh_growth));
}

std::vector<BowIndex::ScoredNode> BowIndex::Rank(const std::vector<double>& scores,
                                                 const std::vector<uint32_t>& slots, size_t k,
                                                 absl::FunctionRef<bool(NodeId)> keep) const {
  std::vector<ScoredNode> candidates;
  candidates.reserve(slots.size());
  for (uint32_t slot : slots) {
    if (scores[slot] > 0.0 && keep(ids_[slot])) candidates.push_back({ids_[slot], scores[slot]});
  }
  const auto better = [](const ScoredNode& a, const ScoredNode& b) {
    return a.score != b.score ? a.score > b.score : a.id.value() < b.id.value();
  };
  k = std::min(k, candidates.size());
  std::partial_sort(candidates.begin(), candidates.begin() + k, candidates.end(), better);
  candidates.resize(k);
  return candidates;
}

std::vector<BowIndex::ScoredNode> BowIndex::Query(const BowBag& query, size_t k,
                                                  absl::FunctionRef<bool(NodeId)> keep) const {
  Require(ValidateBowBag(query).ok(), "Query: invalid query bag");
  std::vector<double> scores(ids_.size(), 0.0);
  std::vector<uint32_t> touched;
  for (const QueryTerm& term : QueryTerms(query)) {
    if (term.word >= postings_.size()) continue;
    for (const Posting& p : postings_[term.word]) {
      if (scores[p.slot] == 0.0) touched.push_back(p.slot);
      scores[p.slot] += Term(term.weight, p.weight);
    }
  }
  return Rank(scores, touched, k, keep);
}

std::vector<BowIndex::ScoredNode> BowIndex::BruteForceQuery(
    const BowBag& query, size_t k, absl::FunctionRef<bool(NodeId)> keep) const {
  Require(ValidateBowBag(query).ok(), "BruteForceQuery: invalid query bag");
  const std::vector<QueryTerm> terms = QueryTerms(query);
  std::vector<double> scores(ids_.size(), 0.0);
  std::vector<uint32_t> slots(ids_.size());
  for (uint32_t slot = 0; slot < ids_.size(); ++slot) {
    slots[slot] = slot;
    const std::vector<BowBag::Entry>& entries = bags_[slot].entries;
    size_t i = 0, j = 0;
    double score = 0.0;
    while (i < terms.size() && j < entries.size()) {
      if (terms[i].word < entries[j].word) {
        ++i;
      } else if (entries[j].word < terms[i].word) {
        ++j;
      } else {
        score += Term(terms[i].weight, weights_[slot][j]);
        ++i;
        ++j;
      }
    }
    scores[slot] = score;
  }
  return Rank(scores, slots, k, keep);
}

size_t BowIndex::MemoryBytes() const {
  size_t bytes = ids_.capacity() * sizeof(NodeId) + bags_.capacity() * sizeof(BowBag) +
                 weights_.capacity() * sizeof(std::vector<float>) +
                 df_.capacity() * sizeof(uint32_t) + idf_.capacity() * sizeof(double) +
                 postings_.capacity() * sizeof(std::vector<Posting>) +
                 id_set_.capacity() * (sizeof(NodeId) + 1);
  for (const BowBag& b : bags_) bytes += b.entries.capacity() * sizeof(BowBag::Entry);
  for (const auto& w : weights_) bytes += w.capacity() * sizeof(float);
  for (const auto& p : postings_) bytes += p.capacity() * sizeof(Posting);
  return bytes;
}

}  // namespace loopmap
