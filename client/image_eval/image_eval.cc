#include "client/image_eval/image_eval.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "base/json_number.h"
#include "base/status_macros.h"
#include "core/appearance/bow/bow_bag.h"
#include "core/appearance/haar_index.h"
#include "core/appearance/haar_signature.h"
#include "core/detection/bayes_loop_filter.h"
#include "core/verification/image_features.h"
#include "opencv2/imgcodecs.hpp"

namespace loopmap {
namespace {

using Clock = std::chrono::steady_clock;
using GroundTruth = std::set<std::pair<int, int>>;  // (query, match), query > match.

double MsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

absl::StatusOr<GroundTruth> LoadGroundTruth(const std::string& dir) {
  GroundTruth from_text, from_bitmap;
  const std::string text_path = dir + "/gt_pairs_DERIVED.txt";
  const std::string bitmap_path = dir + "/samples_GT.bmp";
  const bool have_text = std::filesystem::exists(text_path);
  const bool have_bitmap = std::filesystem::exists(bitmap_path);
  if (!have_text && !have_bitmap) {
    return absl::NotFoundError("no ground truth (gt_pairs_DERIVED.txt or samples_GT.bmp) in " +
                               dir);
  }
  if (have_text) {
    std::ifstream in(text_path);
    std::string line;
    while (std::getline(in, line)) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream fields(line);
      int q = 0, m = 0;
      if (!(fields >> q >> m) || q <= m || m < 1) {
        return absl::DataLossError(absl::StrFormat("%s: bad line \"%s\"", text_path, line));
      }
      from_text.insert({q, m});
    }
  }
  if (have_bitmap) {
    const cv::Mat gt = cv::imread(bitmap_path, cv::IMREAD_GRAYSCALE);
    if (gt.empty()) return absl::DataLossError(bitmap_path + " does not decode");
    for (int r = 0; r < gt.rows; ++r)
      for (int c = 0; c < gt.cols; ++c)
        if (gt.at<uint8_t>(r, c) > 127) from_bitmap.insert({r + 1, c + 1});
  }
  if (have_text && have_bitmap && from_text != from_bitmap) {
    return absl::DataLossError(absl::StrFormat("%s (%d pairs) and %s (%d pairs) disagree",
                                               text_path, from_text.size(), bitmap_path,
                                               from_bitmap.size()));
  }
  return have_text ? from_text : from_bitmap;
}

// Per-method accumulators over the run.
struct MethodRun {
  std::string name;
  std::vector<QueryDecision> decisions;
  std::vector<std::vector<bool>> ranked_correct;
  std::vector<bool> has_loop;
  int true_pairs = 0, true_accepted = 0, false_pairs = 0, false_accepted = 0;
  int loop_queries_correct_accepted = 0;
  double total_ms = 0.0;
  bool pipeline = false;
};

struct Candidate {
  int image = 0;
  double retrieval_score = 0.0;  // Higher = better.
};

// Verifies `candidates` (best first) and records the pipeline decision.
absl::Status RunPipeline(int query, bool has_loop, const std::vector<Candidate>& candidates,
                         const std::vector<ImageFeatures>& features, const std::vector<int>& ids,
                         const GroundTruth& gt, const PerspectiveVerifierOptions& options,
                         MethodRun* run, MethodRun* gated, MethodRun* fused) {
  const auto slot_of = [&](int image) {
    return static_cast<size_t>(std::lower_bound(ids.begin(), ids.end(), image) - ids.begin());
  };
  struct Verified {
    int image;
    int inliers;
    bool accepted;
    size_t rank;
  };
  std::vector<Verified> verified;
  for (size_t r = 0; r < candidates.size(); ++r) {
    LM_ASSIGN_OR_RETURN(PerspectiveVerification v,
                        VerifyPerspective(features[slot_of(query)],
                                          features[slot_of(candidates[r].image)], options));
    const bool is_loop = gt.contains({query, candidates[r].image});
    (is_loop ? run->true_pairs : run->false_pairs) += 1;
    if (v.accepted) (is_loop ? run->true_accepted : run->false_accepted) += 1;
    verified.push_back({candidates[r].image, v.inliers, v.accepted, r});
  }
  // Fused: retrieval score x inliers (for scores in [0, 1] only).
  if (fused != nullptr) {
    QueryDecision f{query, 0, has_loop, false, false, 0.0};
    std::vector<std::pair<double, bool>> scored;
    for (const Verified& v : verified) {
      scored.push_back(
          {candidates[v.rank].retrieval_score * v.inliers, gt.contains({query, v.image})});
      if (!f.detected || scored.back().first > f.score) {
        f = {query, v.image, has_loop, true, scored.back().second, scored.back().first};
      }
    }
    std::stable_sort(scored.begin(), scored.end(),
                     [](const auto& a, const auto& b) { return a.first > b.first; });
    std::vector<bool> ranked;
    for (const auto& [score, is_loop] : scored) ranked.push_back(is_loop);
    fused->decisions.push_back(f);
    fused->ranked_correct.push_back(std::move(ranked));
    fused->has_loop.push_back(has_loop);
  }
  // Gated: the best-retrieved candidate that verification accepts, ranked by
  // its retrieval score.
  QueryDecision g{query, 0, has_loop, false, false, 0.0};
  std::vector<bool> gated_ranked;
  for (const Verified& v : verified) {
    if (!v.accepted) continue;
    const bool is_loop = gt.contains({query, v.image});
    if (!g.detected) {
      g = {query, v.image, has_loop, true, is_loop, candidates[v.rank].retrieval_score};
      if (has_loop && is_loop) ++gated->loop_queries_correct_accepted;
    }
    gated_ranked.push_back(is_loop);
  }
  gated->decisions.push_back(g);
  gated->ranked_correct.push_back(std::move(gated_ranked));
  gated->has_loop.push_back(has_loop);
  gated->true_pairs = run->true_pairs;
  gated->true_accepted = run->true_accepted;
  gated->false_pairs = run->false_pairs;
  gated->false_accepted = run->false_accepted;
  std::stable_sort(verified.begin(), verified.end(),
                   [](const Verified& a, const Verified& b) { return a.inliers > b.inliers; });
  QueryDecision d{query, 0, has_loop, !verified.empty(), false, 0.0};
  std::vector<bool> ranked;
  for (const Verified& v : verified) ranked.push_back(gt.contains({query, v.image}));
  if (!verified.empty()) {
    d.candidate = verified[0].image;
    d.correct = ranked[0];
    d.score = verified[0].inliers;
    if (has_loop && d.correct && verified[0].accepted) ++run->loop_queries_correct_accepted;
  }
  run->decisions.push_back(d);
  run->ranked_correct.push_back(std::move(ranked));
  run->has_loop.push_back(has_loop);
  return absl::OkStatus();
}

void RecordRetrieval(int query, bool has_loop, const std::vector<Candidate>& candidates,
                     const GroundTruth& gt, MethodRun* run) {
  QueryDecision d{query, 0, has_loop, !candidates.empty(), false, 0.0};
  std::vector<bool> ranked;
  for (const Candidate& c : candidates) ranked.push_back(gt.contains({query, c.image}));
  if (!candidates.empty()) {
    d.candidate = candidates[0].image;
    d.correct = ranked[0];
    d.score = candidates[0].retrieval_score;
  }
  run->decisions.push_back(d);
  run->ranked_correct.push_back(std::move(ranked));
  run->has_loop.push_back(has_loop);
}

}  // namespace

absl::Status ImageEvalOptions::Validate() const {
  if (dir.empty()) return absl::InvalidArgumentError("ImageEvalOptions.dir is empty");
  if (exclude_recent < 0 || top_k < 1) {
    return absl::InvalidArgumentError(
        absl::StrFormat("ImageEvalOptions: exclude_recent %d must be >= 0 and top_k %d >= 1",
                        exclude_recent, top_k));
  }
  for (size_t i = 0; i < image_ids.size(); ++i) {
    if (image_ids[i] < 1 || (i > 0 && image_ids[i] <= image_ids[i - 1])) {
      return absl::InvalidArgumentError("ImageEvalOptions.image_ids must ascend from 1");
    }
  }
  LM_RETURN_IF_ERROR(vocabulary.Validate());
  LM_RETURN_IF_ERROR(bow_index.Validate());
  LM_RETURN_IF_ERROR(bayes.Validate());
  return verifier.Validate();
}

absl::StatusOr<ImageEvalReport> RunImageEval(const ImageEvalOptions& options) {
  LM_RETURN_IF_ERROR(options.Validate());
  LM_ASSIGN_OR_RETURN(const GroundTruth gt, LoadGroundTruth(options.dir));
  std::vector<int> ids = options.image_ids;
  if (ids.empty()) {
    for (int n = 1; std::filesystem::exists(options.dir + "/images/" + std::to_string(n) + ".jpg");
         ++n) {
      ids.push_back(n);
    }
  }
  if (ids.empty()) return absl::NotFoundError("no images/<n>.jpg in " + options.dir);

  ImageEvalReport report;
  report.images = static_cast<int>(ids.size());
  const std::set<int> id_set(ids.begin(), ids.end());
  for (const auto& [q, m] : gt) {
    if (id_set.contains(q) && id_set.contains(m)) ++report.ground_truth_pairs;
  }
  auto method = [](std::string name, bool pipeline) {
    MethodRun run;
    run.name = std::move(name);
    run.pipeline = pipeline;
    return run;
  };
  MethodRun haar_retrieval = method("haar_retrieval", false);
  MethodRun bow_retrieval = method("bow_retrieval", false);
  MethodRun haar_pipeline = method("haar_pipeline", true);
  MethodRun bow_pipeline = method("bow_pipeline", true);
  MethodRun haar_gated = method("haar_gated", true);
  MethodRun bow_gated = method("bow_gated", true);
  MethodRun bow_fused = method("bow_fused", false);
  MethodRun bow_bayes = method("bow_bayes", false);
  MethodRun bow_bayes_gated = method("bow_bayes_gated", true);
  BayesLoopFilter bayes(options.bayes);

  HaarIndex haar_index;
  BowVocabulary vocabulary(options.vocabulary);
  BowIndex bow_index(options.bow_index);
  std::vector<ImageFeatures> features;
  const size_t k = std::max<size_t>(options.top_k, 5);  // Recall@5 needs 5.
  double orb_ms = 0.0, haar_ms = 0.0, insert_ms = 0.0;

  for (int query : ids) {
    const std::string path = options.dir + "/images/" + std::to_string(query) + ".jpg";
    if (!std::filesystem::exists(path)) return absl::NotFoundError("missing image " + path);
    const cv::Mat bgr = cv::imread(path, cv::IMREAD_COLOR);
    if (bgr.empty()) return absl::DataLossError(path + " does not decode");

    Clock::time_point t = Clock::now();
    LM_ASSIGN_OR_RETURN(HaarSignature signature, ComputeHaarSignature(bgr, HaarOptions{}));
    const double sig_ms = MsSince(t);
    t = Clock::now();
    LM_ASSIGN_OR_RETURN(ImageFeatures f, ExtractFeatures(bgr, PerspectiveFeatureOptions()));
    const double feat_ms = MsSince(t);
    features.push_back(std::move(f));
    haar_ms += sig_ms;
    orb_ms += feat_ms;

    const int newest = query - 1 - options.exclude_recent;
    const auto eligible = [newest](NodeId id) { return id.value() <= newest; };
    bool has_loop = false;
    for (int m : ids) has_loop |= (m <= newest && gt.contains({query, m}));

    t = Clock::now();
    std::vector<Candidate> haar_candidates;
    for (const auto& s : haar_index.Query(signature, k, eligible)) {
      haar_candidates.push_back({static_cast<int>(s.id.value()), -s.score});
    }
    const double haar_query_ms = MsSince(t);
    t = Clock::now();
    LM_ASSIGN_OR_RETURN(std::vector<BowWordId> words,
                        vocabulary.Quantize(features.back().descriptors));
    std::vector<Candidate> bow_candidates;
    for (const auto& s : bow_index.Query(MakeBowBag(words), k, eligible)) {
      bow_candidates.push_back({static_cast<int>(s.id.value()), s.score});
    }
    const double bow_query_ms = MsSince(t);

    RecordRetrieval(query, has_loop, haar_candidates, gt, &haar_retrieval);
    RecordRetrieval(query, has_loop, bow_candidates, gt, &bow_retrieval);
    haar_retrieval.total_ms += sig_ms + haar_query_ms;
    bow_retrieval.total_ms += feat_ms + bow_query_ms;

    // The probabilistic framework over the same retrieval: the filter's most
    // probable node, decision score = its posterior; gated = that node only
    // if perspective verification accepts it.
    {
      t = Clock::now();
      std::vector<ScoredNode> scored;
      for (const Candidate& c : bow_candidates) {
        scored.push_back({NodeId(c.image), c.retrieval_score});
      }
      const auto eligible_count =
          std::count_if(ids.begin(), ids.end(), [&](int m) { return m <= newest; });
      bayes.Step(scored, eligible_count, [&](NodeId node) {
        // Sequence neighbours: the images before and after it, if eligible.
        std::vector<NodeId> out;
        const auto it = std::lower_bound(ids.begin(), ids.end(), static_cast<int>(node.value()));
        if (it != ids.begin() && *(it - 1) <= newest) out.push_back(NodeId(*(it - 1)));
        if (it != ids.end() && it + 1 != ids.end() && *(it + 1) <= newest) {
          out.push_back(NodeId(*(it + 1)));
        }
        return out;
      });
      const std::optional<LoopHypothesis> best = bayes.Best();
      QueryDecision d{query, 0, has_loop, false, false, 0.0};
      QueryDecision g = d;
      std::vector<bool> ranked, gated_ranked;
      if (best && best->node.value() <= newest) {
        const int image = static_cast<int>(best->node.value());
        d = {query, image, has_loop, true, gt.contains({query, image}), best->posterior};
        ranked.push_back(d.correct);
        const auto slot = [&](int id) {
          return static_cast<size_t>(std::lower_bound(ids.begin(), ids.end(), id) - ids.begin());
        };
        LM_ASSIGN_OR_RETURN(
            PerspectiveVerification v,
            VerifyPerspective(features[slot(query)], features[slot(image)], options.verifier));
        (d.correct ? bow_bayes_gated.true_pairs : bow_bayes_gated.false_pairs) += 1;
        if (v.accepted) {
          (d.correct ? bow_bayes_gated.true_accepted : bow_bayes_gated.false_accepted) += 1;
          g = d;
          gated_ranked.push_back(d.correct);
          if (has_loop && d.correct) ++bow_bayes_gated.loop_queries_correct_accepted;
        }
      }
      bow_bayes.decisions.push_back(d);
      bow_bayes.ranked_correct.push_back(ranked);
      bow_bayes.has_loop.push_back(has_loop);
      bow_bayes_gated.decisions.push_back(g);
      bow_bayes_gated.ranked_correct.push_back(gated_ranked);
      bow_bayes_gated.has_loop.push_back(has_loop);
      const double bayes_ms = MsSince(t);
      bow_bayes.total_ms += feat_ms + bow_query_ms + bayes_ms;
      bow_bayes_gated.total_ms += feat_ms + bow_query_ms + bayes_ms;
    }

    haar_candidates.resize(std::min<size_t>(haar_candidates.size(), options.top_k));
    bow_candidates.resize(std::min<size_t>(bow_candidates.size(), options.top_k));
    t = Clock::now();
    LM_RETURN_IF_ERROR(RunPipeline(query, has_loop, haar_candidates, features, ids, gt,
                                   options.verifier, &haar_pipeline, &haar_gated, nullptr));
    haar_pipeline.total_ms += sig_ms + haar_query_ms + feat_ms + MsSince(t);
    haar_gated.total_ms = haar_pipeline.total_ms;
    t = Clock::now();
    LM_RETURN_IF_ERROR(RunPipeline(query, has_loop, bow_candidates, features, ids, gt,
                                   options.verifier, &bow_pipeline, &bow_gated, &bow_fused));
    bow_pipeline.total_ms += feat_ms + bow_query_ms + MsSince(t);
    bow_gated.total_ms = bow_pipeline.total_ms;
    bow_fused.total_ms = bow_pipeline.total_ms;

    haar_index.Add(NodeId(query), signature);
    t = Clock::now();
    LM_ASSIGN_OR_RETURN(std::vector<BowWordId> grown,
                        vocabulary.QuantizeAndGrow(features.back().descriptors));
    bow_index.Add(NodeId(query), MakeBowBag(grown));
    insert_ms += MsSince(t);
    if (has_loop) ++report.queries_with_loop;
  }

  const double n = static_cast<double>(ids.size());
  report.vocabulary_words = vocabulary.size();
  report.ms_orb_extraction = orb_ms / n;
  report.ms_haar_signature = haar_ms / n;
  report.ms_bow_insert = insert_ms / n;
  for (MethodRun* run : {&haar_retrieval, &bow_retrieval, &haar_pipeline, &bow_pipeline,
                         &haar_gated, &bow_gated, &bow_fused, &bow_bayes, &bow_bayes_gated}) {
    MethodReport m;
    m.name = run->name;
    m.decisions = run->decisions;
    m.pr = ComputePrSummary(run->decisions);
    m.recall_at_1 = RecallAtK(run->ranked_correct, run->has_loop, 1);
    m.recall_at_5 = RecallAtK(run->ranked_correct, run->has_loop, 5);
    m.ms_per_query = run->total_ms / n;
    if (run->pipeline) {
      m.verified_pairs = run->true_pairs + run->false_pairs;
      m.true_pair_accept_rate =
          run->true_pairs > 0 ? static_cast<double>(run->true_accepted) / run->true_pairs : 0.0;
      m.false_pair_accept_rate =
          run->false_pairs > 0 ? static_cast<double>(run->false_accepted) / run->false_pairs : 0.0;
      m.verification_success_rate =
          report.queries_with_loop > 0
              ? static_cast<double>(run->loop_queries_correct_accepted) / report.queries_with_loop
              : 0.0;
    }
    report.methods.push_back(std::move(m));
  }
  return report;
}

std::string ImageEvalReportToJson(const ImageEvalReport& report, const ImageEvalOptions& options) {
  nlohmann::ordered_json methods = nlohmann::ordered_json::array();
  for (const MethodReport& m : report.methods) {
    nlohmann::ordered_json curve = nlohmann::ordered_json::array();
    for (const PrPoint& p : m.pr.curve) {
      curve.push_back({JsonNumber(p.threshold), JsonNumber(p.precision), JsonNumber(p.recall)});
    }
    nlohmann::ordered_json decisions = nlohmann::ordered_json::array();
    for (const QueryDecision& q : m.decisions) {
      decisions.push_back(
          {q.query, q.candidate, JsonNumber(q.score), q.correct ? 1 : 0, q.has_loop ? 1 : 0});
    }
    methods.push_back(
        {{"name", m.name},
         {"average_precision", JsonNumber(m.pr.average_precision)},
         {"recall_at_100_precision", JsonNumber(m.pr.recall_at_full_precision)},
         // -1 when no threshold reaches full precision (+inf in PrSummary).
         {"threshold_at_100_precision", std::isfinite(m.pr.threshold_at_full_precision)
                                            ? m.pr.threshold_at_full_precision
                                            : -1.0},
         {"recall_at_1", JsonNumber(m.recall_at_1)},
         {"recall_at_5", JsonNumber(m.recall_at_5)},
         {"verified_pairs", m.verified_pairs},
         {"true_pair_accept_rate", JsonNumber(m.true_pair_accept_rate)},
         {"false_pair_accept_rate", JsonNumber(m.false_pair_accept_rate)},
         {"verification_success_rate", JsonNumber(m.verification_success_rate)},
         {"ms_per_query", JsonNumber(m.ms_per_query)},
         {"pr_curve_threshold_precision_recall", std::move(curve)},
         {"decisions_query_candidate_score_correct_loop", std::move(decisions)}});
  }
  const nlohmann::ordered_json out = {
      {"dataset", options.dir},
      {"protocol", absl::StrFormat("image i queries images j <= i - %d; one decision per query "
                                   "(top-1 retrieval, or the most-inlier of top %d verified)",
                                   options.exclude_recent + 1, options.top_k)},
      {"images", report.images},
      {"queries_with_loop", report.queries_with_loop},
      {"ground_truth_pairs", report.ground_truth_pairs},
      {"vocabulary_radius_bits", options.vocabulary.radius_bits},
      {"vocabulary_words", report.vocabulary_words},
      {"verifier_min_inliers", options.verifier.min_inliers},
      {"ms_orb_extraction", JsonNumber(report.ms_orb_extraction)},
      {"ms_haar_signature", JsonNumber(report.ms_haar_signature)},
      {"ms_bow_insert", JsonNumber(report.ms_bow_insert)},
      {"methods", std::move(methods)}};
  // One top-level key per line and one method per line: dump(2) would put
  // every point of the PR curves on a line of its own (thousands of lines).
  std::string text = "{\n";
  bool first_key = true;
  for (const auto& [key, value] : out.items()) {
    absl::StrAppend(&text, first_key ? "" : ",\n", "  ", DumpJson(nlohmann::ordered_json(key)),
                    ": ");
    first_key = false;
    if (!value.is_array()) {
      absl::StrAppend(&text, DumpJson(value));
      continue;
    }
    absl::StrAppend(&text, "[");
    for (size_t i = 0; i < value.size(); ++i) {
      absl::StrAppend(&text, i == 0 ? "\n    " : ",\n    ", DumpJson(value[i]));
    }
    absl::StrAppend(&text, value.empty() ? "]" : "\n  ]");
  }
  return text + "\n}\n";
}

}  // namespace loopmap
