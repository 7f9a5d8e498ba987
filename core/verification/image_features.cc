#include "core/verification/image_features.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

#include "absl/strings/str_cat.h"
#include "base/status_macros.h"
#include "opencv2/core.hpp"
#include "opencv2/features2d.hpp"
#include "opencv2/imgproc.hpp"

namespace loopmap {
namespace {

constexpr int kOrbDescriptorBytes = 32;
constexpr int kSiftDescriptorFloats = 128;
// SIFT's largest useful descriptor window on a 64-row panorama is ~30 px wide.
constexpr int kSiftWrapPadding = 32;

int DescriptorType(DescriptorKind kind) { return kind == DescriptorKind::kOrb ? CV_8U : CV_32F; }
int DescriptorCols(DescriptorKind kind) {
  return kind == DescriptorKind::kOrb ? kOrbDescriptorBytes : kSiftDescriptorFloats;
}

// Columns copied from the opposite side on each side of a panorama, so every
// keypoint in the original columns sees real pixels over its whole border at
// every pyramid level.
int WrapPadding(const FeatureOptions& options, int width) {
  int pad = kSiftWrapPadding;
  if (options.kind == DescriptorKind::kOrb) {
    const int border = std::max(options.orb_edge_threshold, options.orb_patch_size);
    pad = static_cast<int>(
              std::ceil(border * std::pow(options.orb_scale_factor, options.orb_levels - 1))) +
          2;
  }
  return std::min(pad, width - 1);
}

cv::Ptr<cv::Feature2D> MakeDetector(const FeatureOptions& options, int max_features) {
  if (options.kind == DescriptorKind::kOrb) {
    return cv::ORB::create(max_features, options.orb_scale_factor, options.orb_levels,
                           options.orb_edge_threshold, /*firstLevel=*/0, /*WTA_K=*/2,
                           cv::ORB::HARRIS_SCORE, options.orb_patch_size,
                           options.orb_fast_threshold);
  }
  return cv::SIFT::create(max_features, options.sift_octave_layers,
                          options.sift_contrast_threshold);
}

int OctaveOf(const cv::KeyPoint& keypoint, DescriptorKind kind) {
  // SIFT packs octave (signed byte), layer and scale into `octave`.
  if (kind == DescriptorKind::kSift) return static_cast<int8_t>(keypoint.octave & 255);
  return keypoint.octave;
}

}  // namespace

absl::Status ValidateImageFeatures(const ImageFeatures& features) {
  if (features.kind != DescriptorKind::kOrb && features.kind != DescriptorKind::kSift) {
    return absl::InvalidArgumentError(
        absl::StrCat("unknown descriptor kind ", static_cast<int>(features.kind)));
  }
  if (features.image_width <= 0 || features.image_height <= 0) {
    return absl::InvalidArgumentError(absl::StrCat("image size ", features.image_width, "x",
                                                   features.image_height, " is not positive"));
  }
  const int n = static_cast<int>(features.keypoints.size());
  if (n > 0 && (features.descriptors.rows != n ||
                features.descriptors.cols != DescriptorCols(features.kind) ||
                features.descriptors.type() != DescriptorType(features.kind))) {
    return absl::InvalidArgumentError(absl::StrCat(
        n, " keypoints but descriptors are ", features.descriptors.rows, "x",
        features.descriptors.cols, " of type ", features.descriptors.type(), "; expected ", n, "x",
        DescriptorCols(features.kind), " of type ", DescriptorType(features.kind)));
  }
  if (n == 0 && features.descriptors.rows != 0) {
    return absl::InvalidArgumentError("descriptors without keypoints");
  }
  for (int i = 0; i < n; ++i) {
    const FeaturePoint& p = features.keypoints[i];
    if (!std::isfinite(p.u) || !std::isfinite(p.v) || !std::isfinite(p.angle_deg) || p.u < 0 ||
        p.v < 0 || p.u >= features.image_width || p.v >= features.image_height || p.octave < -1 ||
        p.octave > 127) {
      return absl::InvalidArgumentError(absl::StrCat("keypoint ", i, " (", p.u, ", ", p.v,
                                                     ", octave ", p.octave,
                                                     ") is outside the image or not finite"));
    }
  }
  return absl::OkStatus();
}

absl::Status FeatureOptions::Validate() const {
  if (kind != DescriptorKind::kOrb && kind != DescriptorKind::kSift) {
    return absl::InvalidArgumentError("FeatureOptions.kind is not kOrb or kSift");
  }
  if (max_features <= 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("FeatureOptions.max_features must be > 0, got ", max_features));
  }
  if (!(orb_scale_factor > 1.0f) || !std::isfinite(orb_scale_factor) || orb_levels < 1 ||
      orb_patch_size < 4 || orb_edge_threshold < 0 || orb_fast_threshold < 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "FeatureOptions ORB settings invalid: scale_factor ", orb_scale_factor, " (> 1), levels ",
        orb_levels, " (>= 1), patch_size ", orb_patch_size, " (>= 4), edge_threshold ",
        orb_edge_threshold, " (>= 0), fast_threshold ", orb_fast_threshold, " (>= 0)"));
  }
  if (!(sift_contrast_threshold > 0.0) || !std::isfinite(sift_contrast_threshold) ||
      sift_octave_layers < 1) {
    return absl::InvalidArgumentError(absl::StrCat(
        "FeatureOptions SIFT settings invalid: contrast_threshold ", sift_contrast_threshold,
        " (> 0), octave_layers ", sift_octave_layers, " (>= 1)"));
  }
  return absl::OkStatus();
}

FeatureOptions PanoramaFeatureOptions() {
  FeatureOptions options;
  options.wrap_columns = true;
  return options;
}

FeatureOptions PerspectiveFeatureOptions() {
  FeatureOptions options;
  options.wrap_columns = false;
  options.orb_levels = 8;
  options.orb_edge_threshold = 31;
  options.orb_patch_size = 31;
  options.orb_fast_threshold = 20;
  return options;
}

absl::StatusOr<ImageFeatures> ExtractFeatures(const cv::Mat& image, const FeatureOptions& options) {
  LM_RETURN_IF_ERROR(options.Validate());
  if (image.empty()) return absl::InvalidArgumentError("cannot extract features: empty image");
  if (image.depth() != CV_8U ||
      (image.channels() != 1 && image.channels() != 3 && image.channels() != 4)) {
    return absl::InvalidArgumentError(
        absl::StrCat("cannot extract features: need an 8-bit grey, BGR or BGRA image, got type ",
                     image.type(), " with ", image.channels(), " channels"));
  }
  const int width = image.cols;
  ImageFeatures features;
  features.kind = options.kind;
  features.image_width = width;
  features.image_height = image.rows;
  features.descriptors = cv::Mat(0, DescriptorCols(options.kind), DescriptorType(options.kind));
  try {
    cv::Mat grey;
    if (image.channels() == 3) {
      cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
    } else if (image.channels() == 4) {
      cv::cvtColor(image, grey, cv::COLOR_BGRA2GRAY);
    } else {
      grey = image;
    }
    const int pad = options.wrap_columns ? WrapPadding(options, width) : 0;
    cv::Mat work = grey;
    if (pad > 0) cv::copyMakeBorder(grey, work, 0, 0, pad, pad, cv::BORDER_WRAP);
    // The padded copy repeats 2*pad columns; ask for proportionally more.
    const int requested =
        static_cast<int>(std::ceil(static_cast<double>(options.max_features) * work.cols / width));

    std::vector<cv::KeyPoint> keypoints;
    cv::Mat descriptors;
    MakeDetector(options, requested)->detectAndCompute(work, cv::noArray(), keypoints, descriptors);

    // Keep keypoints in the original columns (the padding holds copies), the
    // strongest first, ties broken by position so the choice is deterministic.
    std::vector<int> kept;
    for (int i = 0; i < static_cast<int>(keypoints.size()); ++i) {
      const float u = keypoints[i].pt.x - pad;
      if (u >= 0.0f && u < width && keypoints[i].pt.y >= 0.0f && keypoints[i].pt.y < image.rows) {
        kept.push_back(i);
      }
    }
    std::sort(kept.begin(), kept.end(), [&](int a, int b) {
      const cv::KeyPoint& ka = keypoints[a];
      const cv::KeyPoint& kb = keypoints[b];
      if (ka.response != kb.response) return ka.response > kb.response;
      if (ka.pt.y != kb.pt.y) return ka.pt.y < kb.pt.y;
      return ka.pt.x < kb.pt.x;
    });
    if (static_cast<int>(kept.size()) > options.max_features) kept.resize(options.max_features);
    std::sort(kept.begin(), kept.end());

    features.keypoints.reserve(kept.size());
    features.descriptors.create(static_cast<int>(kept.size()), DescriptorCols(options.kind),
                                DescriptorType(options.kind));
    for (int row = 0; row < static_cast<int>(kept.size()); ++row) {
      const cv::KeyPoint& k = keypoints[kept[row]];
      features.keypoints.push_back({k.pt.x - pad, k.pt.y, k.angle, OctaveOf(k, options.kind)});
      descriptors.row(kept[row]).copyTo(features.descriptors.row(row));
    }
  } catch (const cv::Exception& e) {
    return absl::InternalError(absl::StrCat("OpenCV feature extraction failed on a ", width, "x",
                                            image.rows, " image: ", e.what()));
  }
  return features;
}

}  // namespace loopmap
