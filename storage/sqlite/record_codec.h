// How record fields that are not plain numbers or strings are spelled in the
// SQLite schema: edge kinds and closure states as text (readable from the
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

std::string EncodeCovariance(const std::array<double, 9>& covariance);
std::optional<std::array<double, 9>> DecodeCovariance(absl::string_view bytes);

// GraphEdge::information (g2o's upper triangle).
std::string EncodeInformation(const std::array<double, 6>& information);
std::optional<std::array<double, 6>> DecodeInformation(absl::string_view bytes);

}  // namespace loopmap::sqlite_internal

#endif  // LOOPMAP_STORAGE_SQLITE_RECORD_CODEC_H_
