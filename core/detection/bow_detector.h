// Camera (non-panoramic) keyframes: retrieval by an ORB bag of words whose
// vocabulary grows from the map's own keyframes, then perspective
// verification (ratio test + RANSAC on the fundamental matrix); among the
// verified candidates inside the variance gate, the one with the best BoW
// score x inliers is accepted. On the RTAB-Map sample images this ranking
// (bow_fused) is far ahead of Haar retrieval alone: loopmap_image_eval
// measures both, and image_eval_rtabmap_test (make eval) asserts the
// ranking's AP and recall at 100 % precision.
//
// Camera closures constrain position only, like the paper's: a single
// perspective view gives no metric translation without depth.
// Thread-safety: a pure function.
#ifndef LOOPMAP_CORE_DETECTION_BOW_DETECTOR_H_
#define LOOPMAP_CORE_DETECTION_BOW_DETECTOR_H_

#include <string>
#include <vector>

#include "absl/functional/function_ref.h"
#include "absl/status/status.h"
#include "core/appearance/bow/bow_index.h"
#include "core/detection/rank_based_detector.h"
#include "core/verification/perspective_verifier.h"

namespace loopmap {

// The camera detector's verifier: the verifier's defaults with a floor of 20
// inliers (see BowDetectorOptions::verifier).
inline PerspectiveVerifierOptions CameraVerifierOptions() {
  PerspectiveVerifierOptions options;
  options.min_inliers = 20;
  return options;
}

struct BowDetectorOptions {
  BowVocabularyOptions vocabulary;
  // >= 20 inliers at 3 px (the verifier's own default is 30). Random
  // matches can reach that many, but the ranking by BoW score x inliers, not
  // the floor, is what separates here: on the RTAB-Map samples a floor of 30
  // rejects true revisits seen from afar and loses AP and recall, while 20
  // and 15 do equally well, ahead of DBoW2 on the same images
  // (loopmap_image_eval --min_inliers N; image_eval_rtabmap_test asserts
  // the default's). A closure below 100 inliers is still pending until
  // validated (ValidationOptions).
  PerspectiveVerifierOptions verifier = CameraVerifierOptions();
  int top_k = 5;           // Candidates retrieved and verified.
  double min_score = 0.0;  // BoW scores below this are not verified.
  double gate_variance_scale = 1.0;
  double gate_min_radius_m = 1.0;
  double closure_position_sigma_m = 0.5;
  double heading_sigma_rad = 0.5;  // A perspective match says little about yaw here.

  absl::Status Validate() const;
  // Recorded with every audited candidate.
  std::vector<AuditThreshold> Thresholds() const;
};

struct BowQuery {
  NodeId id;
  Pose2 T_world_estimate;
  double variance = 0.0;
  const BowBag* bag = nullptr;
  const ImageFeatures* features = nullptr;
};

struct BowMapView {
  const BowIndex& index;
  const PoseGraph& graph;
  absl::FunctionRef<const ImageFeatures*(NodeId)> features;
  absl::FunctionRef<bool(NodeId)> eligible;
};

Detection DetectBow(const BowQuery& query, const BowMapView& map,
                    const BowDetectorOptions& options);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_DETECTION_BOW_DETECTOR_H_
