// libFuzzer target for DecodeFeatures, the decoder of persisted feature blobs.
// Invariants: never crashes or over-allocates; anything it accepts satisfies
// ValidateImageFeatures and re-encodes to the same bytes. Each input is tried
// as is and with a correct checksum appended, so mutations reach the parser
// behind the CRC.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>

#include "core/verification/feature_codec.h"

namespace {

void CheckOne(std::string_view bytes) {
  const absl::StatusOr<loopmap::ImageFeatures> features = loopmap::DecodeFeatures(bytes);
  if (!features.ok()) return;
  if (!loopmap::ValidateImageFeatures(*features).ok()) std::abort();
  if (loopmap::EncodeFeatures(*features) != bytes) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  CheckOne(bytes);
  std::string checksummed(bytes);
  const uint32_t crc = loopmap::FeatureBlobCrc32(bytes);
  for (int shift = 0; shift < 32; shift += 8) {
    checksummed.push_back(static_cast<char>((crc >> shift) & 0xFF));
  }
  CheckOne(checksummed);
  return 0;
}
