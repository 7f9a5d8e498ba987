// The persisted form of ImageFeatures: a compact little-endian binary blob,
// written once when a keyframe is inserted and read back by verification.
//
// Layout, version 1 (all integers little-endian):
//   u8 version (=1) | u8 kind | u8 descriptor depth (OpenCV) | u8 reserved (=0)
//   u32 image_width | u32 image_height | u32 keypoint count n | u16 descriptor cols
//   n x { f32 u | f32 v | f32 angle_deg | i8 octave }             (13 bytes each)
//   n x descriptor row (cols x element size bytes, row-major)
//   u32 CRC-32 (IEEE 802.3) of every preceding byte
// 500 ORB features take 500 x (13 + 32) + 26 = 22.5 kB.
//
// Guarantees: DecodeFeatures(EncodeFeatures(f)) == f, field for field and byte
// for byte, for every f with ValidateImageFeatures(f) OK. DecodeFeatures never
// reads out of bounds or allocates more than the input's size implies, and
// returns DATA_LOSS for any truncated, extended, bit-flipped (CRC) or otherwise
// inconsistent input; FAILED_PRECONDITION for a newer version than this binary
// knows.
//
// Pure and thread-safe.
#ifndef LOOPMAP_CORE_VERIFICATION_FEATURE_CODEC_H_
#define LOOPMAP_CORE_VERIFICATION_FEATURE_CODEC_H_

#include <cstdint>
#include <string>
#include <string_view>

#include "absl/status/statusor.h"
#include "core/verification/image_features.h"

namespace loopmap {

inline constexpr uint8_t kFeatureCodecVersion = 1;

// Precondition: ValidateImageFeatures(features) is OK; otherwise the blob is
// not guaranteed to decode.
std::string EncodeFeatures(const ImageFeatures& features);

absl::StatusOr<ImageFeatures> DecodeFeatures(std::string_view bytes);

// The CRC-32 (IEEE 802.3, as zlib's crc32) a blob ends with; exposed so tests
// and fuzzers can forge well-checksummed blobs.
uint32_t FeatureBlobCrc32(std::string_view bytes);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_VERIFICATION_FEATURE_CODEC_H_
