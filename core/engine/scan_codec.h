// Persisted form of a keyframe's 2-D scan: the raw ranges, from which the
// Scan Context and ICP points are recomputed at start (cheap, and keeps the
// stored bytes independent of descriptor options).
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

}  // namespace loopmap

#endif  // LOOPMAP_CORE_ENGINE_SCAN_CODEC_H_
