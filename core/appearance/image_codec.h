// Decoding of images received from outside (robots, tools) into the 8-bit BGR
// cv::Mat every other core module consumes.
//
// Guarantees: only JPEG and PNG are accepted (identified by their magic bytes,
// so no other OpenCV codec is ever exposed to outside bytes); the input size
// and the decoded pixel count are bounded before any pixel buffer is
// allocated, so a small "decompression bomb" cannot exhaust memory; a
// truncated file is rejected instead of being returned half grey. Every
// failure is INVALID_ARGUMENT with a message naming the problem; no exception
// escapes.
//
// Thread-safety: DecodeImage is a pure function, safe to call concurrently.
#ifndef LOOPMAP_CORE_APPEARANCE_IMAGE_CODEC_H_
#define LOOPMAP_CORE_APPEARANCE_IMAGE_CODEC_H_

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "opencv2/core/mat.hpp"

namespace loopmap {

struct ImageDecodeOptions {
  // Largest encoded input accepted. Default 16 MiB: a high-quality 4K JPEG or
  // an 8-megapixel PNG fits; raising it mostly raises per-request memory.
  size_t max_bytes = size_t{16} << 20;

  // Largest decoded width * height accepted, checked from the file header
  // before decoding. Default 64 Mi pixels (192 MiB of BGR), far above any
  // robot camera or unwarped panorama, yet a bound on what one request costs.
  int64_t max_pixels = int64_t{64} << 20;

  // INVALID_ARGUMENT unless 0 < max_bytes <= 1 GiB and 0 < max_pixels <= 2^30.
  absl::Status Validate() const;
};

// Decodes a JPEG or PNG into an 8-bit, 3-channel BGR image (CV_8UC3).
// Greyscale becomes BGR, an alpha channel is dropped (not composited) and
// 16-bit PNGs are scaled to 8 bits. EXIF orientation is ignored on purpose:
// geometry (panorama bearings, calibrated intrinsics) is defined on the
// sensor's pixel layout, not on how a viewer would rotate it.
// INVALID_ARGUMENT for empty, oversized, non-JPEG/PNG, truncated, too many
// pixels, or undecodable input, and for invalid options.
absl::StatusOr<cv::Mat> DecodeImage(std::string_view encoded_bytes,
                                    const ImageDecodeOptions& options);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_APPEARANCE_IMAGE_CODEC_H_
