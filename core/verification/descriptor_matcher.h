// MatchFeatures: putative correspondences between two keyframes' features by
// descriptor similarity alone (no geometry): brute-force 2-nearest neighbours
// with Lowe's ratio test, optionally a mutual (cross) check. Hamming distance
// for ORB, L2 for SIFT, chosen from ImageFeatures::kind.
//
// Deterministic: ties go to the lowest candidate index. Pure and thread-safe.
#ifndef LOOPMAP_CORE_VERIFICATION_DESCRIPTOR_MATCHER_H_
#define LOOPMAP_CORE_VERIFICATION_DESCRIPTOR_MATCHER_H_

#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/verification/image_features.h"

namespace loopmap {

struct MatchOptions {
  // Default 0.8 (Lowe 2004). A query feature is matched only if its nearest
  // candidate is closer than ratio x the second nearest. Lower values keep
  // fewer, more distinctive matches; 1 keeps all but exact ties.
  double ratio = 0.8;
  // Default false. Also require the query feature to be the candidate's
  // nearest query feature. Removes many-to-one matches (repetitive texture) at
  // the cost of some true matches; the distance matrix is shared, so it is
  // nearly free.
  bool mutual_check = false;

  // INVALID_ARGUMENT unless 0 < ratio <= 1.
  absl::Status Validate() const;
};

struct FeatureMatch {
  int query_index = 0;      // Row in the query's keypoints/descriptors.
  int candidate_index = 0;  // Row in the candidate's.
  float distance = 0.0f;    // Descriptor distance (Hamming bits or L2).

  friend bool operator==(const FeatureMatch&, const FeatureMatch&) = default;
};

// Matches, in ascending query_index. A query feature needs at least two
// candidate features for the ratio test, so a candidate with fewer than two
// features yields no matches. INVALID_ARGUMENT if the options are invalid, the
// descriptor kinds differ or either side fails ValidateImageFeatures; INTERNAL
// if OpenCV throws.
absl::StatusOr<std::vector<FeatureMatch>> MatchFeatures(const ImageFeatures& query,
                                                        const ImageFeatures& candidate,
                                                        const MatchOptions& options);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_VERIFICATION_DESCRIPTOR_MATCHER_H_
