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

namespace {

template <size_t N>
std::string EncodeDoubles(const std::array<double, N>& values) {
  std::string bytes(8 * N, '\0');
  for (size_t i = 0; i < N; ++i) {
    const uint64_t bits = std::bit_cast<uint64_t>(values[i]);
    for (size_t b = 0; b < 8; ++b) bytes[i * 8 + b] = static_cast<char>((bits >> (8 * b)) & 0xff);
  }
  return bytes;
}

template <size_t N>
std::optional<std::array<double, N>> DecodeDoubles(absl::string_view bytes) {
  if (bytes.size() != 8 * N) return std::nullopt;
  std::array<double, N> values{};
  for (size_t i = 0; i < N; ++i) {
    uint64_t bits = 0;
    for (size_t b = 0; b < 8; ++b) {
      bits |= static_cast<uint64_t>(static_cast<unsigned char>(bytes[i * 8 + b])) << (8 * b);
    }
    values[i] = std::bit_cast<double>(bits);
  }
  return values;
}

}  // namespace

std::string EncodeCovariance(const std::array<double, 9>& covariance) {
  return EncodeDoubles(covariance);
}

std::optional<std::array<double, 9>> DecodeCovariance(absl::string_view bytes) {
  return DecodeDoubles<9>(bytes);
}

std::string EncodeInformation(const std::array<double, 6>& information) {
  return EncodeDoubles(information);
}

std::optional<std::array<double, 6>> DecodeInformation(absl::string_view bytes) {
  return DecodeDoubles<6>(bytes);
}

}  // namespace loopmap::sqlite_internal
