// Persisted forms of a keyframe's range data. The 2-D scan: the raw ranges,
// from which the Scan Context and ICP points are recomputed at start (cheap,
// and keeps the stored bytes independent of descriptor options). A
// panorama's per-column depth: the ranges alone.
#ifndef LOOPMAP_CORE_ENGINE_SCAN_CODEC_H_
#define LOOPMAP_CORE_ENGINE_SCAN_CODEC_H_

#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"

namespace loopmap {

struct StoredScan {
  double angle_min = 0.0;
  double angle_increment = 0.0;
  std::vector<float> ranges;
};

std::string EncodeScan(const StoredScan& scan);
// DATA_LOSS on corrupt bytes.
absl::StatusOr<StoredScan> DecodeScan(std::string_view bytes);

std::string EncodeDepth(const std::vector<float>& depth);
// DATA_LOSS on corrupt bytes.
absl::StatusOr<std::vector<float>> DecodeDepth(std::string_view bytes);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_ENGINE_SCAN_CODEC_H_
