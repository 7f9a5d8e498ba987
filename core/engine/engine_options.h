// EngineOptions: every threshold of the keyframe pipeline, typed, with the
// paper's values as defaults where the paper gives them.
#ifndef LOOPMAP_CORE_ENGINE_ENGINE_OPTIONS_H_
#define LOOPMAP_CORE_ENGINE_ENGINE_OPTIONS_H_

#include <optional>

#include "absl/status/status.h"
#include "core/appearance/haar_signature.h"
#include "core/appearance/image_codec.h"
#include "core/detection/bayes_loop_filter.h"
#include "core/detection/bow_detector.h"
#include "core/detection/laser_detector.h"
#include "core/detection/proposed_loop_gate.h"
#include "core/detection/rank_based_options.h"
#include "core/engine/incremental_backend.h"
#include "core/engine/scan_odometry.h"
#include "core/graph/node_diff.h"
#include "core/graph/optimizer/se2_optimizer.h"
#include "core/graph/relaxation.h"
#include "core/graph/variance_model.h"
#include "core/planning/loop_closing_planner.h"
#include "core/verification/image_features.h"
#include "core/verification/panorama_verifier.h"

namespace loopmap {

// What corrects the graph after an accepted closure.
enum class GraphBackend {
  // Duckett, Marsland & Shapiro's relaxation, the paper's choice (§5.1).
  kRelaxation = 1,
  // Least squares over the whole graph in g2o's EDGE_SE2 convention,
  // warm-started from the current estimate (OptimizeSe2 with `optimizer`: on
  // Se2GaussNewton by default, Ceres with optimizer.backend kCeres).
  kBatch = 2,
  // iSAM2-style incremental smoothing (core/engine/incremental_backend.h):
  // only the part of the graph a closure touches is re-eliminated.
  kIncremental = 3,
};

// Active validation (paper §5.2): how doubtful a closure must be to be held
// pending while the robot is sent to look again, and how later matches judge
// it. By default only image closures can be pending: a laser log or a TUC-style
// proposal stream comes from a run that cannot be sent anywhere, so a pending
// closure there could only ever time out.
struct ValidationOptions {
  // Every default below was chosen on the simulated aliased-near world (two
  // corridors painted alike, so the detector is fooled): tests/eval/
  // sim_eval_test.cc runs it for 20 seeds through loopmapd (make eval, table
  // in build/sim_eval_aliased_near.md). To weigh another value, start
  // loopmapd with its flag and run `loopmap sim --world aliased-near --seed N`.
  //
  // Image closures (panorama rank-based, camera BoW) verified by fewer
  // inliers than this are pending; 0 disables. The paper's uncertain band is
  // 20-35 SURF correspondences; 20 is our detectors' own minimum too, but our
  // Haar+ORB verifier counts many more inliers than SURF, so the band's edge
  // is set where false closures end on aliased-near: at 35 most of them
  // stayed in the final maps.
  int uncertain_below_inliers = 100;
  // An image closure is doubtful too when another verified candidate, at
  // least this far from the chosen one and with at least this fraction of
  // its inliers, looks as good: the place has a look-alike (perceptual
  // aliasing), whatever the inlier count. 0 (default) disables: on
  // aliased-near it left as many false closures and revoked as many true
  // ones, because the first false closure of a fold has no look-alike
  // candidate yet (its true place is unvisited).
  double ambiguous_alternative_m = 0.0;
  double ambiguous_inlier_ratio = 0.7;
  // An image closure that would move the robot farther than this from its
  // estimate is doubtful too. 0 disables. The first false closure of each
  // fold of an aliased-near map moves the robot further than almost every
  // true one does; validation still confirms some because the look-alike
  // corridor goes on matching (their true place is unvisited).
  double doubtful_correction_m = 0.5;
  // A laser closure that would move the robot farther than this from its
  // estimate is pending until the next keyframes' registrations agree (the
  // rules below, any accepted registration judging); 0 (default) never.
  // On the dev CARMEN logs (carmen_eval_test) no false laser closure needs
  // it, and validation takes the keyframes that would have closed the next
  // loops, costing revisits. For a robot that is sent to look again.
  double laser_doubtful_correction_m = 0.0;
  // Robot proposals whose own score is below this are pending; 0 (default)
  // never, for the reason above. For a robot that does obey navigation.
  double proposed_uncertain_below_score = 0.0;
  // Keyframes after the closure in which a match is looked for; no match by
  // then restores (paper: n up to 3).
  int max_attempts = 3;
  // At attempt n a match within radius_per_attempt * n * node spacing of the
  // closure's matched node validates; a match elsewhere invalidates (1.25 n x).
  double radius_per_attempt = 1.25;
  // Only a confident match judges a pending closure: one verified by at least
  // this many inliers (unset: uncertain_below_inliers, the band's upper edge).
  // A weaker match counts as no match at that attempt. Evidence from inside
  // the uncertain band cannot settle a doubt raised by evidence from inside
  // it: on aliased-near most folds of the map began with a pending closure
  // "validated" by a weak match to the look-alike corridor.
  std::optional<int> validating_min_inliers;
  // A match also validates when it lies within this of where the closure,
  // if true, puts the robot (its corrected estimate carried on by odometry):
  // another pass through the same place has nodes metres from node k but
  // centimetres from the robot. A false closure's match lies farther from
  // that place than a true one's; at the attempt-1 radius (1.25 m) many
  // false closures were validated this way.
  double expected_radius_m = 0.6;
  // The paper's rule: a match within 1.25 n x of node k validates. False
  // judges by where the closure puts the robot alone (expected_radius_m):
  // that revokes more true closures and can leave a map worse than its
  // odometry, while the rule's one weakness (a look-alike within 1.25 n x)
  // is what absence_margin_m covers.
  bool validate_near_matched_node = true;
  // A match validates only if it favours the closure over its absence: it
  // must not lie closer, by more than this, to where odometry alone (the
  // closure undone) puts the robot than to where the closure puts it. This
  // weighs the two hypotheses the paper's rule leaves unweighed: a look-alike
  // a metre or two away is within 1.25 n x of node k, yet the robot, there
  // all along, keeps matching where its odometry says it is. Negative
  // disables. The margin sits between what true closures' matches show on
  // aliased-near and what the false closure the paper's rule left showed.
  double absence_margin_m = 0.3;
  // Default false. True: a position-only panorama closure that validation
  // accepts gets its metric pose as a second loop edge
  // (closure_reregistration.h). It fixes what position-only poses cost where
  // validation is right (make demo's run: map RMSE 0.710 -> 0.441 m), but a
  // look-alike that validation lets through registers as its twin place and
  // joins the map with a centimetre sigma: on aliased-near (20 seeds, make
  // eval) 2 false closures were left in one run (0 without), and 45 true
  // closures were revoked instead of 6 (tests/integration/demo_run_test.cc;
  // the eval's table with loopmapd --reregister-validated on).
  bool reregister_validated = false;
  int ValidatingMinInliers() const {
    return validating_min_inliers.value_or(uncertain_below_inliers);
  }

  absl::Status Validate() const;
};

// The check after each solve (survey: "optimize and validate"): a new
// closure the corrected graph cannot agree with is quarantined, i.e. it
// leaves the graph before it is published, and its record and audit say why.
struct QuarantineOptions {
  // e^T Omega e of the new loop edge at the solution, g2o's convention. 0
  // disables. 16.27 is the 99.9 % quantile of chi-square with 3 degrees of
  // freedom: a consistent closure exceeds it once in a thousand.
  double max_loop_chi2 = 16.27;

  absl::Status Validate() const;
};

// How loop candidates are chosen from the appearance retrieval (§5.1).
enum class LoopFramework {
  // The top S candidates below T_S, gated, verified; the closest wins.
  kRankBased = 1,
  // A Bayes filter per robot over "new place" and the known nodes; the node
  // it believes in (posterior > 0.8) is the one candidate, then gated and
  // verified like the rank-based ones. Image keyframes only.
  kBayes = 2,
};
const char* LoopFrameworkName(LoopFramework framework);

struct EngineOptions {
  ImageDecodeOptions decode;  // Size limit for encoded images (16 MiB).
  HaarOptions haar;           // m = 60 coefficients, scanned weights.
  // ORB, extracted once at insert; small-patch settings for 64-row
  // panoramas, OpenCV's stock ORB for ordinary camera images.
  FeatureOptions panorama_features = PanoramaFeatureOptions();
  FeatureOptions camera_features = PerspectiveFeatureOptions();
  PanoramaVerifierOptions verifier;                     // Ratio test + column-shift RANSAC.
  RankBasedOptions detection;                           // S, T_S, gate, correspondences, T_D.
  LoopFramework framework = LoopFramework::kRankBased;  // Per map (server/map_options.h).
  BayesFilterOptions bayes;            // Angeli's 0.9 / 0.1 transitions, posterior 0.8.
  int bayes_retrieved = 20;            // Candidates scored per keyframe for the filter.
  ProposedLoopOptions proposed_loops;  // Chi-square gate on robots' own candidates.
  LaserDetectorOptions laser;          // Scan Context + point-to-line ICP for scans.
  ScanOdometryOptions scan_odometry;   // Consecutive scans registered into the odometry edge.
  BowDetectorOptions camera;           // ORB bag of words + perspective RANSAC.
  PlannerOptions planner;              // Active loop closing: D_max 25 m, D_I 7 m.
  ValidationOptions validation;        // Which closures are pending, and what judges them.
  QuarantineOptions quarantine;        // New loop's residual chi2 <= 16.27 after the solve.
  VarianceModelOptions variance;       // +6 % of distance travelled.
  // Default: kBatch, which converges where 20 relaxation sweeps leave most
  // of a long loop's error in place (`loopmap sim --world loop` against a
  // loopmapd --backend relaxation).
  // kIncremental is much faster per closure on large maps
  // (server_backend_bench) but revokes more true closures in closed loop
  // (make eval: build/sim_eval_aliased_near_incremental.md against
  // sim_eval_aliased_near.md).
  GraphBackend backend = GraphBackend::kBatch;
  RelaxationOptions relaxation;  // 20 Duckett iterations after a closure.
  Se2OptimizerOptions optimizer = WarmStartOptimizerOptions();
  IncrementalBackendOptions incremental;  // kIncremental: ServerSmootherOptions().
  // Context gating (survey): with a position prior, candidates farther from
  // it than this many prior sigmas (plus their own variance) are not searched.
  double position_prior_sigmas = 3.0;
  // Odometry jumps longer than this between two keyframes are refused as bad
  // input: they are a reset or a unit error, not motion.
  double max_step_m = 100.0;
  // What an operator rollback reports of the nodes it moves: every node
  // counts, the largest moves are listed.
  NodeDiffOptions rollback_moves = {.min_move_m = 1e-3, .max_listed_moves = 100};

  absl::Status Validate() const;

  // The optimiser starts from the map's current estimate (the previous
  // solution plus odometry), not from a fresh spanning tree.
  static Se2OptimizerOptions WarmStartOptimizerOptions() {
    Se2OptimizerOptions options;
    options.initialization = Se2Initialization::kFromProblem;
    return options;
  }
};

}  // namespace loopmap

#endif  // LOOPMAP_CORE_ENGINE_ENGINE_OPTIONS_H_
