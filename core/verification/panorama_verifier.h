// VerifyPanoramaPair: geometric verification of a loop-closure candidate for
// two unwarped 360-degree panoramas taken at (nearly) the same place.
//
// On such panoramas a heading change is a circular horizontal shift of every
// column and leaves rows in place (core/panorama.h), so the model has one
// parameter: the shift du. Descriptor matches (descriptor_matcher.h) whose row
// offset |v_q - v_c| is small vote for their own circular du; RANSAC with
// 1-point hypotheses picks the shift with the most matches within a heading
// tolerance, then the heading is refined as the circular median of the
// inliers' shifts:
//     heading_change_rad = theta_query - theta_candidate
//                        = PanoramaHeadingFromShift(median(u_q - u_c), W).
// Parallax from a translation between the two places spreads du; the
// tolerance sets how much spread still counts as "the same place".
//
// A rejection ("12 inliers < 20") is a normal result, not an error; so is
// a malformed input pair, whose reason names the problem.
//
// Deterministic: with at most max_hypotheses usable matches every match is
// tried; otherwise hypotheses are drawn from a PRNG seeded by options.seed.
// Pure and thread-safe.
#ifndef LOOPMAP_CORE_VERIFICATION_PANORAMA_VERIFIER_H_
#define LOOPMAP_CORE_VERIFICATION_PANORAMA_VERIFIER_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "core/verification/descriptor_matcher.h"
#include "core/verification/image_features.h"

namespace loopmap {

struct PanoramaVerifierOptions {
  // Ratio test 0.8, no mutual check by default; see MatchOptions.
  MatchOptions matching;
  // Default 0.1 rad (5.7 degrees, 5 columns at W = 320). A match is an inlier
  // if its circular shift, as an angle, is within this of the hypothesis.
  // Larger values tolerate more parallax (places further apart) but let more
  // chance matches in: a random match is an inlier with probability
  // tolerance / pi.
  double heading_tolerance_rad = 0.1;
  // Default 0.1 (6 rows at H = 64). Matches whose row offset exceeds this
  // fraction of the image height are ignored: a heading change keeps rows, a
  // small translation moves them little.
  double max_row_offset_fraction = 0.1;
  // Default 500. RANSAC hypotheses. If there are at most this many usable
  // matches, each one is tried exactly once (exhaustive, seed-independent).
  int max_hypotheses = 500;
  // Default 0x10095. Seed for hypothesis sampling when matches exceed
  // max_hypotheses.
  uint64_t seed = 0x10095;
  // Default 20 (Lui & Jarvis: closures with 20-35 correspondences need active
  // validation, fewer are not closures). The pair is `accepted` iff it has at
  // least this many inliers.
  int min_inliers = 20;

  // INVALID_ARGUMENT unless matching is valid, 0 < heading_tolerance_rad < pi,
  // 0 <= max_row_offset_fraction <= 1, max_hypotheses >= 1, min_inliers >= 1.
  absl::Status Validate() const;
};

struct PanoramaVerification {
  int matches = 0;  // Putative matches after the ratio (and mutual) test.
  int inliers = 0;  // Matches consistent with the estimated column shift.
  // theta_query - theta_candidate, wrapped to (-pi, pi]; 0 if inliers == 0.
  double heading_change_rad = 0.0;
  // 1-sigma spread of the inliers' individual heading votes (1.4826 x MAD),
  // floored at one column's quantisation (2 pi / W / sqrt(12)). It is the
  // per-feature spread, not the standard error of the median, because
  // parallax errors are correlated across features; pi if inliers == 0.
  double heading_sigma_rad = 0.0;
  double inlier_ratio = 0.0;  // inliers / matches; 0 if there are no matches.
  bool accepted = false;      // inliers >= options.min_inliers.
  std::string reason;         // E.g. "rejected: 12 inliers < 20 (of 40 matches)".
  // The inlier correspondences, for a later metric step (e.g. Umeyama on
  // stereo points, ALGORITHMS.md §4).
  std::vector<FeatureMatch> inlier_matches;
};

// Never fails: invalid options or an incompatible pair (different descriptor
// kinds or image sizes, invalid features) give accepted == false with the
// reason.
PanoramaVerification VerifyPanoramaPair(const ImageFeatures& query, const ImageFeatures& candidate,
                                        const PanoramaVerifierOptions& options);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_VERIFICATION_PANORAMA_VERIFIER_H_
