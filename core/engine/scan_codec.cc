#include "core/engine/scan_codec.h"

#include <cstdint>
#include <cstring>

#include "absl/strings/str_format.h"

namespace loopmap {
namespace {

constexpr uint8_t kScanCodecVersion = 1;
constexpr size_t kHeaderBytes = 1 + 8 + 8 + 4;

template <typename T>
void Put(std::string& out, T value) {
  char bytes[sizeof(T)];
  std::memcpy(bytes, &value, sizeof(T));  // Little-endian hosts only (x86-64, arm64).
  out.append(bytes, sizeof(T));
}

template <typename T>
T Get(const char* at) {
  T value;
  std::memcpy(&value, at, sizeof(T));
  return value;
}

}  // namespace

std::string EncodeScan(const StoredScan& scan) {
  std::string out;
  out.reserve(kHeaderBytes + 4 * scan.ranges.size());
  out.push_back(static_cast<char>(kScanCodecVersion));
  Put(out, scan.angle_min);
  Put(out, scan.angle_increment);
  Put(out, static_cast<uint32_t>(scan.ranges.size()));
  for (float r : scan.ranges) Put(out, r);
  return out;
}

absl::StatusOr<StoredScan> DecodeScan(std::string_view bytes) {
  if (bytes.size() < kHeaderBytes || static_cast<uint8_t>(bytes[0]) != kScanCodecVersion) {
    return absl::DataLossError("stored scan: bad header");
  }
  StoredScan scan;
  scan.angle_min = Get<double>(bytes.data() + 1);
  scan.angle_increment = Get<double>(bytes.data() + 9);
  const uint32_t n = Get<uint32_t>(bytes.data() + 17);
  if (bytes.size() != kHeaderBytes + 4 * static_cast<size_t>(n)) {
    return absl::DataLossError(absl::StrFormat("stored scan: %d ranges need %d bytes, have %d", n,
                                               kHeaderBytes + 4 * static_cast<size_t>(n),
                                               bytes.size()));
  }
  scan.ranges.resize(n);
  if (n > 0) std::memcpy(scan.ranges.data(), bytes.data() + kHeaderBytes, 4 * n);
  return scan;
}

constexpr uint8_t kDepthCodecVersion = 1;

std::string EncodeDepth(const std::vector<float>& depth) {
  std::string out;
  out.reserve(1 + 4 + 4 * depth.size());
  out.push_back(static_cast<char>(kDepthCodecVersion));
  Put(out, static_cast<uint32_t>(depth.size()));
  for (float d : depth) Put(out, d);
  return out;
}

absl::StatusOr<std::vector<float>> DecodeDepth(std::string_view bytes) {
  if (bytes.size() < 5 || static_cast<uint8_t>(bytes[0]) != kDepthCodecVersion) {
    return absl::DataLossError("stored depth: bad header");
  }
  const uint32_t n = Get<uint32_t>(bytes.data() + 1);
  if (bytes.size() != 5 + 4 * static_cast<size_t>(n)) {
    return absl::DataLossError(absl::StrFormat("stored depth: %d values need %d bytes, have %d", n,
                                               5 + 4 * static_cast<size_t>(n), bytes.size()));
  }
  std::vector<float> depth(n);
  if (n > 0) std::memcpy(depth.data(), bytes.data() + 5, 4 * n);
  return depth;
}

}  // namespace loopmap
