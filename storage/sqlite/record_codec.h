// How record fields that are not plain numbers or strings are spelled in the
// SQLite schema: edge kinds, closure states, descriptor kinds, audit stages
// and outcomes, detectors and pose methods as text (readable from the
// sqlite3 shell), covariances as 72-byte blobs of 9 little-endian IEEE doubles
// and edge information as 48-byte blobs of 6.
// Parse functions return nullopt for bytes loopmap never writes; callers turn
// that into DATA_LOSS naming the row. Pure functions.
#ifndef LOOPMAP_STORAGE_SQLITE_RECORD_CODEC_H_
#define LOOPMAP_STORAGE_SQLITE_RECORD_CODEC_H_

#include <array>
#include <optional>
#include <string>

#include "absl/strings/string_view.h"
#include "core/graph/pose_graph.h"
#include "core/map_edit.h"

namespace loopmap::sqlite_internal {

const char* EdgeKindText(EdgeKind kind);
std::optional<EdgeKind> ParseEdgeKind(absl::string_view text);

std::optional<ClosureState> ParseClosureState(absl::string_view text);

// The inverses of the names in core/map_edit.h.
std::optional<DescriptorRecordKind> ParseDescriptorRecordKind(absl::string_view text);
std::optional<AuditStage> ParseAuditStage(absl::string_view text);
std::optional<AuditOutcome> ParseAuditOutcome(absl::string_view text);
// ClosureDetectorText's inverse; "rank_based/haar" is how maps written before
// ORB verification named the rank-based detector. A proposal's source is the
// evidence's method_detail (ParsePoseMethod).
std::optional<ClosureDetector> ParseClosureDetector(absl::string_view text);
// PoseMethodText's inverse: the method, and method_detail into `detail`; a
// text no version names is kUnknown with the text as its detail.
PoseMethod ParsePoseMethod(absl::string_view text, std::string* detail);

std::string EncodeCovariance(const std::array<double, 9>& covariance);
std::optional<std::array<double, 9>> DecodeCovariance(absl::string_view bytes);

// GraphEdge::information (g2o's upper triangle).
std::string EncodeInformation(const std::array<double, 6>& information);
std::optional<std::array<double, 6>> DecodeInformation(absl::string_view bytes);

}  // namespace loopmap::sqlite_internal

#endif  // LOOPMAP_STORAGE_SQLITE_RECORD_CODEC_H_
