#include "client/image_eval/pr_metrics.h"

#include <algorithm>
#include <limits>

namespace loopmap {

PrSummary ComputePrSummary(const std::vector<QueryDecision>& decisions) {
  PrSummary summary;
  summary.threshold_at_full_precision = std::numeric_limits<double>::infinity();
  std::vector<const QueryDecision*> detected;
  for (const QueryDecision& d : decisions) {
    if (d.has_loop) ++summary.positives;
    if (d.detected) detected.push_back(&d);
  }
  std::sort(detected.begin(), detected.end(),
            [](const QueryDecision* a, const QueryDecision* b) { return a->score > b->score; });
  int tp = 0, fp = 0;
  double previous_recall = 0.0;
  bool perfect = true;
  for (size_t i = 0; i < detected.size(); ++i) {
    (detected[i]->correct ? tp : fp) += 1;
    // Queries tied on the score are accepted together.
    if (i + 1 < detected.size() && detected[i + 1]->score == detected[i]->score) continue;
    PrPoint p;
    p.threshold = detected[i]->score;
    p.precision = static_cast<double>(tp) / (tp + fp);
    p.recall = summary.positives > 0 ? static_cast<double>(tp) / summary.positives : 0.0;
    summary.average_precision += (p.recall - previous_recall) * p.precision;
    previous_recall = p.recall;
    if (fp > 0) perfect = false;
    if (perfect) {
      summary.recall_at_full_precision = p.recall;
      summary.threshold_at_full_precision = p.threshold;
    }
    summary.curve.push_back(p);
  }
  return summary;
}

double RecallAtK(const std::vector<std::vector<bool>>& ranked_correct,
                 const std::vector<bool>& has_loop, int k) {
  int positives = 0, hits = 0;
  for (size_t q = 0; q < ranked_correct.size(); ++q) {
    if (!has_loop[q]) continue;
    ++positives;
    const auto& ranks = ranked_correct[q];
    const size_t n = std::min(ranks.size(), static_cast<size_t>(std::max(k, 0)));
    if (std::any_of(ranks.begin(), ranks.begin() + n, [](bool c) { return c; })) ++hits;
  }
  return positives > 0 ? static_cast<double>(hits) / positives : 0.0;
}

}  // namespace loopmap
