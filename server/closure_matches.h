// The verified matches of an image closure, for the audit page to draw
// between the two keyframes' images.
//
// The engine keeps a node's features, not the matches a verification found,
// so they are recomputed from the two stored keyframes by the engine's own
// steps: PrepareKeyframe (decode, the same feature options) and, for
// panoramas, VerifyPanoramaPair with the map's verifier options. Extraction
// and verification are deterministic, so these are the inliers the detector
// counted (the closure's own inlier count is shown beside them).
#ifndef LOOPMAP_SERVER_CLOSURE_MATCHES_H_
#define LOOPMAP_SERVER_CLOSURE_MATCHES_H_

#include <array>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/engine/engine_options.h"
#include "loopmap/v1/map_service.pb.h"

namespace loopmap {

struct ClosureMatches {
  int query_width = 0, query_height = 0;
  int matched_width = 0, matched_height = 0;
  int matches = 0;  // Putative, after the ratio test.
  int inliers = 0;
  // Per inlier: query u, v, then matched u, v (pixels).
  std::vector<std::array<float, 4>> inlier_pixels;
  std::string reason;  // The verifier's verdict.
};

// NOT_FOUND when a keyframe carried no image; FAILED_PRECONDITION for
// perspective images (only panorama pairs are verified this way);
// INVALID_ARGUMENT when a stored image no longer decodes.
absl::StatusOr<ClosureMatches> RecomputeClosureMatches(const v1::Keyframe& query,
                                                       const v1::Keyframe& matched,
                                                       const EngineOptions& options);

}  // namespace loopmap

#endif  // LOOPMAP_SERVER_CLOSURE_MATCHES_H_
