// Reading and writing 3-D g2o pose-graph files (VERTEX_SE3:QUAT,
// EDGE_SE3:QUAT, FIX), as in se-sync's sphere2500 and torus3D.
//
//   VERTEX_SE3:QUAT id x y z qx qy qz qw
//   EDGE_SE3:QUAT   i j x y z qx qy qz qw  I11 I12 .. I16 I22 .. I66
// (21 upper-triangular information values, row by row, order x y z qx qy qz).
// Ids, odometry/loop kinds, FIX and files without vertices behave as in
// se2_graph_io.h (poses then come from chained odometry). Quaternions are
// normalised on reading. Errors name the source and 1-based line.
// Thread-safety: pure functions.
#ifndef LOOPMAP_CLIENT_GRAPH_IO_SE3_GRAPH_IO_H_
#define LOOPMAP_CLIENT_GRAPH_IO_SE3_GRAPH_IO_H_

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "core/graph/optimizer/se3_problem.h"

namespace loopmap {

struct Se3GraphFile {
  Se3Problem problem;
  std::vector<int64_t> file_ids;
  bool has_vertices = false;
};

absl::StatusOr<Se3GraphFile> ParseSe3Graph(std::string_view text, std::string_view source);
absl::StatusOr<Se3GraphFile> ReadSe3GraphFile(const std::string& path);

// g2o text of `graph` with `poses`, 17 significant digits (exact round trip).
std::string WriteSe3Graph(const Se3GraphFile& graph, const std::vector<Pose3>& poses);

}  // namespace loopmap

#endif  // LOOPMAP_CLIENT_GRAPH_IO_SE3_GRAPH_IO_H_
