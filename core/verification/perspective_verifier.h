// PerspectiveVerifier: geometric verification of a loop-closure candidate
// between two ordinary (pinhole, unwrapped) camera images: ratio-test
// descriptor matches, then a RANSAC fit of the fundamental matrix (general 3-D
// scene, any camera motion) or a homography (planar scene or pure rotation),
// scored by its inlier count.
//
// "Rejected" is a result, not an error: VerifyPerspective returns a
// PerspectiveVerification with accepted = false and a reason naming the
// counts. Errors are reserved for invalid inputs and options. OpenCV
// exceptions are caught at the call and returned as INTERNAL.
//
// Deterministic (OpenCV's RANSAC seeds its own RNG per call). Pure and
// thread-safe. For 360-degree panoramas use panorama_verifier.h instead.
#ifndef LOOPMAP_CORE_VERIFICATION_PERSPECTIVE_VERIFIER_H_
#define LOOPMAP_CORE_VERIFICATION_PERSPECTIVE_VERIFIER_H_

#include <array>
#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/verification/descriptor_matcher.h"
#include "core/verification/image_features.h"

namespace loopmap {

enum class PerspectiveModel : uint8_t { kFundamental = 1, kHomography = 2 };
enum class PerspectiveRansac : uint8_t { kClassic = 1, kUsac = 2 };

struct PerspectiveVerifierOptions {
  // Default ratio 0.8, no mutual check (descriptor_matcher.h).
  MatchOptions match;
  // Default kFundamental: valid for any rigid scene; a homography is stricter
  // (fewer false inliers) but loses true loops seen from another position.
  PerspectiveModel model = PerspectiveModel::kFundamental;
  // Default 3 px. RANSAC inlier threshold (epipolar distance or transfer
  // error). Larger tolerates blur and lens distortion, admits more outliers.
  double ransac_threshold_px = 3.0;
  // Default kUsac: OpenCV's USAC (SPRT early rejection of bad models, local
  // optimisation) instead of classic RANSAC. It keeps the camera pipeline's
  // precision and recall and is faster, most of all in the tail, because
  // unrelated pairs, which classic RANSAC runs to max_iterations, are given
  // up early; bench/camera_detection_bench times one keyframe's detection +
  // verification (p50 / p99), loopmap_image_eval (image_eval_rtabmap_test)
  // the pipeline's AP, recall and time per query. USAC finds a few more
  // inliers in unrelated pairs, so more of them pass a given min_inliers
  // (the eval's false_pair_accept_rate).
  PerspectiveRansac ransac = PerspectiveRansac::kUsac;
  // Default 0.99. RANSAC confidence; with max_iterations bounds run time.
  double confidence = 0.99;
  // Default 2000.
  int max_iterations = 2000;
  // Default 30. Accept only with at least this many inliers. A fundamental
  // matrix has 7 degrees of freedom, so random matches reach ~15-25 inliers
  // at 3 px on 500-feature images; true revisits reach 40+.
  int min_inliers = 30;
  // Default 0 (off). Also require inliers / matches >= this.
  double min_inlier_ratio = 0.0;
  // INVALID_ARGUMENT for invalid match options, a non-positive threshold, a
  // confidence outside (0, 1), fewer than 1 iteration, min_inliers below the
  // model's minimal sample (8 fundamental, 4 homography) or a ratio outside
  // [0, 1].
  absl::Status Validate() const;
};

struct PerspectiveVerification {
  bool accepted = false;
  int matches = 0;            // Ratio-test matches fed to RANSAC.
  int inliers = 0;            // RANSAC inliers of the best model (0 if none).
  double inlier_ratio = 0.0;  // inliers / matches (0 if no matches).
  // Row-major model (F: x_q^T F x_c = 0; H: x_q ~ H x_c), zeros if none.
  std::array<double, 9> model = {};
  std::string reason;  // E.g. "rejected: 12 inliers < 30 (of 40 matches)".
};

// Verifies `candidate` against `query`. INVALID_ARGUMENT if the options are
// invalid or the features fail ValidateImageFeatures or have different
// kinds; INTERNAL if OpenCV throws.
absl::StatusOr<PerspectiveVerification> VerifyPerspective(
    const ImageFeatures& query, const ImageFeatures& candidate,
    const PerspectiveVerifierOptions& options);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_VERIFICATION_PERSPECTIVE_VERIFIER_H_
