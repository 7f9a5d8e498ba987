// ImageFeatures: the local features of one keyframe image (keypoints plus one
// descriptor row each), extracted once when the keyframe is inserted and
// persisted (feature_codec.h) so verification never re-reads pixels.
//
// ExtractFeatures is tuned for the small unwarped panoramas the map uses
// (320 x 64): ORB's default 31-pixel border and patch would leave only a few
// usable rows at that height, so the defaults use a 15-pixel patch, 3 pyramid
// levels and a low FAST threshold. With `wrap_columns` the image is treated as
// a full circle: corners on the left/right seam are detected and described
// with the pixels from the other side, so a circular column shift of the image
// (a pure heading change, core/panorama.h) yields the same features shifted.
//
// Pure and thread-safe; deterministic for identical pixels and options.
#ifndef LOOPMAP_CORE_VERIFICATION_IMAGE_FEATURES_H_
#define LOOPMAP_CORE_VERIFICATION_IMAGE_FEATURES_H_

#include <cstdint>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "opencv2/core/mat.hpp"

namespace loopmap {

// The descriptor family, which fixes the descriptor layout and its distance:
// kOrb: 32 bytes (CV_8U) per row, Hamming; kSift: 128 floats (CV_32F), L2.
enum class DescriptorKind : uint8_t { kOrb = 1, kSift = 2 };

// One keypoint, in pixels of the original image (u right, v down, origin at the
// top-left pixel's corner as OpenCV reports it).
struct FeaturePoint {
  float u = 0.0f;
  float v = 0.0f;
  float angle_deg = 0.0f;  // OpenCV's orientation, degrees in [0, 360); -1 if none.
  int octave = 0;          // Pyramid level it was detected at (0 = full size).

  friend bool operator==(const FeaturePoint&, const FeaturePoint&) = default;
};

struct ImageFeatures {
  DescriptorKind kind = DescriptorKind::kOrb;
  int image_width = 0;
  int image_height = 0;
  std::vector<FeaturePoint> keypoints;
  // One row per keypoint, same order; CV_8U x 32 for kOrb, CV_32F x 128 for
  // kSift. Empty (0 rows) when no keypoint was found.
  cv::Mat descriptors;
};

// OK iff the image size is positive, descriptors have one row per keypoint with
// the kind's type and width, and every keypoint is finite and inside the image.
// Otherwise INVALID_ARGUMENT.
absl::Status ValidateImageFeatures(const ImageFeatures& features);

struct FeatureOptions {
  // Default kOrb. kOrb is ~10x faster to extract and match and 16x smaller to
  // store; kSift is more robust to blur and scale change.
  DescriptorKind kind = DescriptorKind::kOrb;
  // Default 500. Upper bound on keypoints kept (strongest first). More features
  // give more matches on textured scenes at linear storage and quadratic
  // matching cost.
  int max_features = 500;
  // Default false. Treat the image as a 360-degree panorama whose left and
  // right edges touch: detect and describe across the seam. Enable for
  // panoramas only; on a perspective image it would invent seam features.
  bool wrap_columns = false;

  // ORB only. Default 1.2 (OpenCV's). Pyramid scale step; smaller steps give
  // finer scale coverage but need more levels for the same range.
  float orb_scale_factor = 1.2f;
  // ORB only. Default 3 (OpenCV: 8). Pyramid levels. A 64-row panorama
  // shrinks below the patch size after a few levels; more levels only help on
  // larger images.
  int orb_levels = 3;
  // ORB only. Default 15 (OpenCV: 31). Border in pixels (per level) where no
  // keypoint is detected. Must be small on 64-row images, or no rows are left.
  int orb_edge_threshold = 15;
  // ORB only. Default 15 (OpenCV: 31). Side of the patch the orientation and
  // the binary test pattern are computed over. Smaller patches fit small
  // images but are less distinctive.
  int orb_patch_size = 15;
  // ORB only. Default 10 (OpenCV: 20). FAST intensity threshold. Lower values
  // find corners on low-contrast renderings at the cost of weaker keypoints.
  int orb_fast_threshold = 10;

  // SIFT only. Default 0.04 (OpenCV's). Lower values keep lower-contrast
  // extrema: more features, more of them unstable.
  double sift_contrast_threshold = 0.04;
  // SIFT only. Default 3 (OpenCV's). Layers per octave.
  int sift_octave_layers = 3;

  // INVALID_ARGUMENT on a non-positive count, a scale factor <= 1, fewer than
  // one level, a patch smaller than 4 pixels, a negative edge or FAST
  // threshold, or a non-positive SIFT contrast threshold or layer count.
  absl::Status Validate() const;
};

// The defaults above plus wrap_columns: for the map's small unwarped panoramas.
FeatureOptions PanoramaFeatureOptions();

// OpenCV's stock ORB settings (8 levels, 31-pixel patch and border, FAST
// threshold 20), no wrap: for perspective images of ~640 x 480. On the RTAB-Map
// 512 x 384 sample they separate loop from non-loop pairs ~5x by match count,
// against ~1.8x with the small-panorama defaults.
FeatureOptions PerspectiveFeatureOptions();

// Extracts features from an 8-bit grey, BGR or BGRA image.
// INVALID_ARGUMENT for an empty image, another pixel type, or invalid options;
// INTERNAL if OpenCV throws. An image without texture yields zero keypoints,
// which is a valid result. The result satisfies ValidateImageFeatures.
absl::StatusOr<ImageFeatures> ExtractFeatures(const cv::Mat& image, const FeatureOptions& options);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_VERIFICATION_IMAGE_FEATURES_H_
