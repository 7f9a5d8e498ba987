#include "server/closure_matches.h"

#include "absl/strings/str_cat.h"
#include "core/engine/prepare_keyframe.h"
#include "core/verification/panorama_verifier.h"
#include "server/proto_convert.h"

namespace loopmap {

absl::StatusOr<ClosureMatches> RecomputeClosureMatches(const v1::Keyframe& query,
                                                       const v1::Keyframe& matched,
                                                       const EngineOptions& options) {
  for (const v1::Keyframe* keyframe : {&query, &matched}) {
    if (keyframe->image().empty()) {
      return absl::NotFoundError(absl::StrCat("keyframe ", keyframe->seq(), " of robot \"",
                                              keyframe->robot_id(), "\" carried no image"));
    }
    if (!keyframe->panoramic()) {
      return absl::FailedPreconditionError(
          "matches are drawn for panorama pairs only (perspective images are not stored "
          "with their calibration)");
    }
  }
  absl::StatusOr<PreparedKeyframe> q = PrepareKeyframe(FromProto(query), options);
  if (!q.ok()) return q.status();
  absl::StatusOr<PreparedKeyframe> m = PrepareKeyframe(FromProto(matched), options);
  if (!m.ok()) return m.status();
  const PanoramaVerification verification =
      VerifyPanoramaPair(*q->features, *m->features, options.verifier);
  ClosureMatches out;
  out.query_width = q->features->image_width;
  out.query_height = q->features->image_height;
  out.matched_width = m->features->image_width;
  out.matched_height = m->features->image_height;
  out.matches = verification.matches;
  out.inliers = verification.inliers;
  out.reason = verification.reason;
  for (const FeatureMatch& match : verification.inlier_matches) {
    const FeaturePoint& a = q->features->keypoints[match.query_index];
    const FeaturePoint& b = m->features->keypoints[match.candidate_index];
    out.inlier_pixels.push_back({a.u, a.v, b.u, b.v});
  }
  return out;
}

}  // namespace loopmap
