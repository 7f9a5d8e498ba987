// Camera (non-panoramic) keyframes: retrieval by an ORB bag of words whose
// vocabulary grows from the map's own keyframes, then perspective
// verification (ratio test + RANSAC on the fundamental matrix); among the
// verified candidates inside the variance gate, the one with the best BoW
// score x inliers is accepted. On the RTAB-Map sample images this ranking
// (bow_fused) gives AP 0.957 and recall 0.932 at 100 % precision, against
// Haar's AP 0.427 for retrieval alone (loopmap_image_eval, make eval).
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
  // matches reach 15-25 inliers, but the ranking by BoW score x inliers, not
  // the floor, is what separates here: on the RTAB-Map samples the floor at
  // 30 rejects true revisits seen from afar (AP 0.946, recall 0.909 at 100 %
  // precision), at 20 or 15 it gives AP 0.957 and recall 0.932; DBoW2 on the
  // same images, 0.93-0.95 and 0.89-0.92. A closure below 100 inliers is
  // still pending until validated (ValidationOptions).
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
