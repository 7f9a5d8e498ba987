// Reading and writing 2-D pose-graph files: g2o (VERTEX_SE2, EDGE_SE2, FIX)
// and TORO (VERTEX2, EDGE2).
//
// The two formats differ in the order of the upper-triangular information
// matrix on an edge line:
//   g2o  EDGE_SE2 i j dx dy dth  I_xx I_xy I_xt I_yy I_yt I_tt
//   TORO EDGE2    i j dx dy dth  I_xx I_xy I_yy I_tt I_xt I_yt
// Both put the information in the measurement frame (g2o's EDGE_SE2 meaning).
// Lines may mix the two vocabularies; each is parsed by its own tag. Blank
// lines and lines starting with '#' are skipped; other unknown tags are an
// error (so a 3-D file is not silently read as an empty 2-D graph).
//
// File ids need not be dense: nodes are numbered 0..N-1 in ascending file-id
// order and `file_ids` maps back. An edge whose file ids are consecutive
// (to == from + 1) is odometry, every other edge a loop. When some node has no
// VERTEX line (e.g. se-sync's manhattan), ALL poses are initialised by chaining
// odometry from the first node (falling back to a spanning tree for nodes the
// chain misses) and `has_vertices` is false. FIX lines fill problem.fixed;
// without any, node 0 is the gauge.
//
// Errors: INVALID_ARGUMENT naming the source (file name) and 1-based line for a
// malformed line; NOT_FOUND / UNAVAILABLE when the file cannot be opened or read.
// Thread-safety: pure functions.
#ifndef LOOPMAP_CLIENT_GRAPH_IO_SE2_GRAPH_IO_H_
#define LOOPMAP_CLIENT_GRAPH_IO_SE2_GRAPH_IO_H_

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/graph/optimizer/se2_problem.h"

namespace loopmap {

struct Se2GraphFile {
  Se2Problem problem;
  std::vector<int64_t> file_ids;  // file_ids[k] is node k's id in the file.
  bool has_vertices = false;      // Every node had a VERTEX line.
};

// `source` names the text in error messages (usually the path).
absl::StatusOr<Se2GraphFile> ParseSe2Graph(std::string_view text, std::string_view source);
absl::StatusOr<Se2GraphFile> ReadSe2GraphFile(const std::string& path);

enum class Se2FileFormat { kG2o = 1, kToro = 2 };

// Text of `graph` with poses `poses` (usually the optimised ones; pass
// graph.problem.poses for the input), using graph.file_ids as ids. Numbers are
// written with 17 significant digits and the gauge as FIX lines (in TORO
// too), so Parse(Write(g)) reproduces g exactly.
std::string WriteSe2Graph(const Se2GraphFile& graph, const std::vector<Pose2>& poses,
                          Se2FileFormat format);
absl::Status WriteSe2GraphFile(const std::string& path, const Se2GraphFile& graph,
                               const std::vector<Pose2>& poses, Se2FileFormat format);

// Reads a whole file; shared by the readers. NOT_FOUND if it cannot be opened.
absl::StatusOr<std::string> ReadTextFile(const std::string& path);

}  // namespace loopmap

#endif  // LOOPMAP_CLIENT_GRAPH_IO_SE2_GRAPH_IO_H_
