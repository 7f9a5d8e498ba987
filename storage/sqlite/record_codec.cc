#include "storage/sqlite/record_codec.h"

#include <bit>
#include <cstdint>
#include <initializer_list>
#include <utility>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"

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

// The enum value whose `name` is `text`, among `values`.
template <typename Enum, typename NameFn>
std::optional<Enum> ParseByName(absl::string_view text, std::initializer_list<Enum> values,
                                NameFn name) {
  for (Enum value : values) {
    if (text == name(value)) return value;
  }
  return std::nullopt;
}

}  // namespace

std::optional<DescriptorRecordKind> ParseDescriptorRecordKind(absl::string_view text) {
  using K = DescriptorRecordKind;
  return ParseByName(text, {K::kHaar, K::kOrb, K::kRaw, K::kBow, K::kDepth, K::kScan},
                     DescriptorRecordKindName);
}

std::optional<AuditStage> ParseAuditStage(absl::string_view text) {
  using S = AuditStage;
  return ParseByName(text,
                     {S::kRetrieval, S::kGate, S::kVerification, S::kSelection, S::kBayes,
                      S::kBackend, S::kProposedGate},
                     AuditStageName);
}

std::optional<AuditOutcome> ParseAuditOutcome(absl::string_view text) {
  using O = AuditOutcome;
  return ParseByName(text, {O::kRejected, O::kAccepted, O::kPending, O::kNotSelected, O::kProposed},
                     AuditOutcomeName);
}

std::optional<ClosureDetector> ParseClosureDetector(absl::string_view text) {
  using D = ClosureDetector;
  if (text == "rank_based/haar") return D::kRankBased;
  if (absl::StartsWith(text, absl::StrCat(ClosureDetectorName(D::kProposed), "/"))) {
    return D::kProposed;
  }
  return ParseByName(text, {D::kRankBased, D::kBow, D::kLaser}, ClosureDetectorName);
}

PoseMethod ParsePoseMethod(absl::string_view text, std::string* detail) {
  using M = PoseMethod;
  detail->clear();
  // The two that carry a detail, then the plain names.
  for (auto [method, separator] :
       {std::pair{M::kPanoramaDepth, ": "}, std::pair{M::kProposed, ":"}}) {
    const std::string prefix = absl::StrCat(PoseMethodName(method), separator);
    if (absl::StartsWith(text, prefix)) {
      *detail = std::string(text.substr(prefix.size()));
      return method;
    }
  }
  if (std::optional<PoseMethod> named = ParseByName(
          text, {M::kPositionOnly, M::kPanoramaColumnShift, M::kBowPerspective, M::kScanIcp},
          PoseMethodName)) {
    return *named;
  }
  *detail = std::string(text);
  return M::kUnknown;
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
