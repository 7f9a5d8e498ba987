// RunImageEval: appearance-based loop-closure evaluation on an ordered image
// sequence with a ground-truth loop matrix (the RTAB-Map sample layout:
// images/<n>.jpg for n = 1..N, gt_pairs_DERIVED.txt and/or samples_GT.bmp).
//
// Protocol: images are processed in order, like a robot adding keyframes.
// Image i queries only images j <= i - 1 - exclude_recent (default: j < i - 2,
// so the two previous frames, which overlap by odometry, are never
// candidates), then is added to the map. Four methods run side by side:
//   haar_retrieval  HaarIndex top-1, decision score = -HaarScore;
//   bow_retrieval   BowIndex top-1 (vocabulary grown from the images so far),
//                   decision score = BoW score;
//   haar_pipeline / bow_pipeline  the top_k retrieved candidates verified by
//                   VerifyPerspective; the candidate with most inliers is the
//                   decision, decision score = its inlier count;
//   haar_gated / bow_gated  the same verification used as a gate: the
//                   best-retrieved candidate that passes it is the decision,
//                   decision score = its retrieval score (the DBoW2 /
//                   RTAB-Map arrangement); no decision if none passes;
//   bow_fused       the verified candidate with the largest BoW score x
//                   inliers, decision score = that product (verification
//                   rates: see bow_pipeline, same pairs);
//   bow_bayes       the probabilistic framework (core/detection/
//                   bayes_loop_filter.h) stepped with the BoW retrieval,
//                   sequence neighbours as the graph: its most probable node,
//                   decision score = the posterior;
//   bow_bayes_gated the same node only if perspective verification accepts
//                   it (what the framework proposes to the validations).
// A query "has a loop" if some eligible j is a ground-truth match.
//
// Pure with respect to the filesystem it reads; not thread-safe to share
// options while running (they are copied).
#ifndef LOOPMAP_CLIENT_IMAGE_EVAL_IMAGE_EVAL_H_
#define LOOPMAP_CLIENT_IMAGE_EVAL_IMAGE_EVAL_H_

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "client/image_eval/pr_metrics.h"
#include "core/appearance/bow/bow_index.h"
#include "core/appearance/bow/bow_vocabulary.h"
#include "core/detection/bayes_loop_filter.h"
#include "core/detection/bow_detector.h"
#include "core/verification/perspective_verifier.h"

namespace loopmap {

struct ImageEvalOptions {
  // Dataset folder (holds images/ and the ground truth). Required.
  std::string dir;
  // Default empty = 1..N for every images/<n>.jpg. Otherwise the image
  // numbers to use, ascending (a fast subset for tests).
  std::vector<int> image_ids;
  // Default 2. Candidates for image i are j <= i - 1 - exclude_recent.
  int exclude_recent = 2;
  // Default 5. Candidates retrieved and, in the pipelines, verified.
  int top_k = 5;
  BowVocabularyOptions vocabulary;
  BowIndexOptions bow_index;
  // Default: the server's camera detector's (bow_detector.h), so the
  // pipelines measure what the server runs.
  PerspectiveVerifierOptions verifier = CameraVerifierOptions();
  BayesFilterOptions bayes;  // bow_bayes: Angeli's transition and likelihood.
  // INVALID_ARGUMENT for an empty dir, exclude_recent < 0, top_k < 1,
  // non-ascending ids or invalid nested options.
  absl::Status Validate() const;
};

struct MethodReport {
  std::string name;
  PrSummary pr;
  double recall_at_1 = 0.0;
  double recall_at_5 = 0.0;
  // Pipelines only: among verified (query, candidate) pairs that are ground
  // truth loops, the fraction accepted; among the other pairs, the fraction
  // (wrongly) accepted; and the fraction of loop queries whose accepted
  // decision is correct (the end-to-end verification success).
  double true_pair_accept_rate = 0.0;
  double false_pair_accept_rate = 0.0;
  double verification_success_rate = 0.0;
  int verified_pairs = 0;
  // One per query image, in order (query, candidate, score, correct, loop).
  std::vector<QueryDecision> decisions;
  // Mean wall time per query image, feature extraction included.
  double ms_per_query = 0.0;
};

struct ImageEvalReport {
  int images = 0;
  int queries_with_loop = 0;
  int ground_truth_pairs = 0;
  size_t vocabulary_words = 0;
  double ms_orb_extraction = 0.0;  // Mean per image.
  double ms_haar_signature = 0.0;
  double ms_bow_insert = 0.0;  // QuantizeAndGrow + Add, after the query.
  std::vector<MethodReport> methods;
};

// NOT_FOUND if the folder, an image or the ground truth is missing;
// DATA_LOSS if an image does not decode or the two ground-truth files
// disagree; otherwise errors of the stages.
absl::StatusOr<ImageEvalReport> RunImageEval(const ImageEvalOptions& options);

std::string ImageEvalReportToJson(const ImageEvalReport& report, const ImageEvalOptions& options);

}  // namespace loopmap

#endif  // LOOPMAP_CLIENT_IMAGE_EVAL_IMAGE_EVAL_H_
