#include "storage/sqlite/record_codec.h"

#include <bit>
#include <cstdint>

namespace loopmap::sqlite_internal {

const char* EdgeKindText(EdgeKind kind) { return kind == EdgeKind::kLoop ? "loop" : "odometry"; }

std::optional<EdgeKind> ParseEdgeKind(absl::string_view text) {
  if (text == "odometry") return EdgeKind::kOdometry;
  if (text == "loop") return EdgeKind::kLoop;
  return std::nullopt;
}

std::optional<ClosureState> ParseClosureState(absl::string_view text) {
  for (ClosureState state :
       {ClosureState::kCandidate, ClosureState::kRejected, ClosureState::kPending,
        ClosureState::kAccepted, ClosureState::kRevoked}) {
    if (text == ClosureStateName(state)) return state;
  }
  return std::nullopt;
}

std::string EncodeCovariance(const std::array<double, 9>& covariance) {
  std::string bytes(72, '\0');
  for (size_t i = 0; i < 9; ++i) {
    const uint64_t bits = std::bit_cast<uint64_t>(covariance[i]);
    for (size_t b = 0; b < 8; ++b) bytes[i * 8 + b] = static_cast<char>((bits >> (8 * b)) & 0xff);
  }
  return bytes;
}

std::optional<std::array<double, 9>> DecodeCovariance(absl::string_view bytes) {
  if (bytes.size() != 72) return std::nullopt;
  std::array<double, 9> covariance{};
  for (size_t i = 0; i < 9; ++i) {
    uint64_t bits = 0;
    for (size_t b = 0; b < 8; ++b) {
      bits |= static_cast<uint64_t>(static_cast<unsigned char>(bytes[i * 8 + b])) << (8 * b);
    }
    covariance[i] = std::bit_cast<double>(bits);
  }
  return covariance;
}

}  // namespace loopmap::sqlite_internal
