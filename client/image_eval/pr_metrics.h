// Precision-recall metrics of a loop-closure detector that makes one decision
// per query image (RTAB-Map's convention): the query's best candidate with a
// decision score (higher = more confident). At a threshold t every query with
// score >= t is a detection; it is a true positive if its candidate closes a
// ground-truth loop with the query, otherwise a false positive (also when the
// query has a loop but the candidate is the wrong image). Recall divides by
// the queries that have at least one eligible ground-truth match.
//
// Pure functions over values; thread-safe.
#ifndef LOOPMAP_CLIENT_IMAGE_EVAL_PR_METRICS_H_
#define LOOPMAP_CLIENT_IMAGE_EVAL_PR_METRICS_H_

#include <vector>

namespace loopmap {

struct QueryDecision {
  int query = 0;
  int candidate = 0;      // The proposed image (0 if none).
  bool has_loop = false;  // Some eligible candidate is a ground-truth match.
  bool detected = false;  // A candidate was proposed at all.
  bool correct = false;   // The proposed candidate is a ground-truth match.
  double score = 0.0;     // Decision score; higher = more confident.
};

struct PrPoint {
  double threshold = 0.0;
  double precision = 1.0;
  double recall = 0.0;
};

struct PrSummary {
  // One point per distinct score, descending threshold (recall ascending).
  std::vector<PrPoint> curve;
  // Area under the step-wise curve: sum over points of
  // (recall_k - recall_{k-1}) * precision_k.
  double average_precision = 0.0;
  // Largest recall at a threshold where precision is exactly 1 (0 if the most
  // confident detection is wrong).
  double recall_at_full_precision = 0.0;
  // The lowest threshold reaching that recall (+inf if none).
  double threshold_at_full_precision = 0.0;
  int positives = 0;  // Queries with has_loop.
};

PrSummary ComputePrSummary(const std::vector<QueryDecision>& decisions);

// Fraction of queries with a loop for which one of the first k ranked
// candidates is correct; ranked_correct[q][r] says whether rank r of query q
// is a ground-truth match. Queries without a loop are ignored. 0 if none.
double RecallAtK(const std::vector<std::vector<bool>>& ranked_correct,
                 const std::vector<bool>& has_loop, int k);

}  // namespace loopmap

#endif  // LOOPMAP_CLIENT_IMAGE_EVAL_PR_METRICS_H_
