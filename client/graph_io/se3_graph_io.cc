#include "client/graph_io/se3_graph_io.h"

#include <algorithm>
#include <cmath>

#include "absl/container/flat_hash_map.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "client/graph_io/graph_file_parsing.h"
#include "client/graph_io/se2_graph_io.h"

namespace loopmap {
namespace {

using graph_io_internal::DenseIds;
using graph_io_internal::LineError;
using graph_io_internal::MakeDenseIds;
using graph_io_internal::ParseFields;
using graph_io_internal::ParseFixLine;

Pose3 PoseFrom(const double* d) {
  return {Eigen::Vector3d(d[0], d[1], d[2]), Eigen::Quaterniond(d[6], d[3], d[4], d[5])};
}

}  // namespace

absl::StatusOr<Se3GraphFile> ParseSe3Graph(std::string_view text_std, std::string_view source_std) {
  const absl::string_view text(text_std.data(), text_std.size());
  const absl::string_view source(source_std.data(), source_std.size());
  struct RawVertex {
    int64_t id;
    Pose3 pose;
  };
  struct RawEdge {
    int64_t from, to;
    Pose3 z;
    Eigen::Matrix<double, 6, 6> information;
  };
  std::vector<RawVertex> vertices;
  std::vector<RawEdge> edges;
  std::vector<int64_t> fixed_ids, ints;
  std::vector<double> d;
  int line_number = 0;
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    ++line_number;
    std::vector<absl::string_view> tokens =
        absl::StrSplit(line, absl::ByAnyChar(" \t\r"), absl::SkipEmpty());
    if (tokens.empty() || tokens[0].front() == '#') continue;
    const absl::string_view tag = tokens[0];
    if (tag == "VERTEX_SE3:QUAT") {
      if (auto s = ParseFields(tokens, 1, 7, ints, d, source, line_number); !s.ok()) return s;
      Pose3 pose = PoseFrom(d.data());
      if (pose.q.norm() < 1e-9) return LineError(source, line_number, "zero quaternion");
      pose.q.normalize();
      vertices.push_back({ints[0], pose});
    } else if (tag == "EDGE_SE3:QUAT") {
      if (auto s = ParseFields(tokens, 2, 7 + 21, ints, d, source, line_number); !s.ok()) {
        return s;
      }
      RawEdge e{ints[0], ints[1], PoseFrom(d.data()), {}};
      if (e.z.q.norm() < 1e-9) return LineError(source, line_number, "zero quaternion");
      e.z.q.normalize();
      int k = 7;
      for (int r = 0; r < 6; ++r) {
        for (int c = r; c < 6; ++c) {
          e.information(r, c) = e.information(c, r) = d[k++];
        }
      }
      if (e.from == e.to) {
        return LineError(source, line_number,
                         absl::StrFormat("edge joins vertex %d to itself", e.from));
      }
      edges.push_back(e);
    } else if (tag == "FIX") {
      if (absl::Status st = ParseFixLine(tokens, source, line_number, fixed_ids); !st.ok()) {
        return st;
      }
    } else {
      return LineError(source, line_number,
                       absl::StrFormat("unknown tag \"%s\" in a 3-D graph file", tag));
    }
  }
  std::vector<int64_t> vertex_ids;
  for (const RawVertex& v : vertices) vertex_ids.push_back(v.id);
  std::vector<std::pair<int64_t, int64_t>> edge_ends;
  for (const RawEdge& e : edges) edge_ends.push_back({e.from, e.to});
  DenseIds ids = MakeDenseIds(vertex_ids, edge_ends);
  Se3GraphFile out;
  out.file_ids = std::move(ids.file_ids);
  absl::flat_hash_map<int64_t, int64_t>& dense = ids.dense;
  Se3Problem& problem = out.problem;
  problem.poses.assign(out.file_ids.size(), Pose3{});
  std::vector<bool> seen(out.file_ids.size(), false);
  for (const RawVertex& v : vertices) {
    const int64_t k = dense[v.id];
    if (seen[k]) {
      return absl::InvalidArgumentError(
          absl::StrFormat("%s: vertex %d is defined twice", source, v.id));
    }
    seen[k] = true;
    problem.poses[k] = v.pose;
  }
  for (const RawEdge& e : edges) {
    problem.edges.push_back({NodeId(dense[e.from]), NodeId(dense[e.to]),
                             e.to == e.from + 1 ? EdgeKind::kOdometry : EdgeKind::kLoop, e.z,
                             e.information});
  }
  for (int64_t id : fixed_ids) {
    auto it = dense.find(id);
    if (it == dense.end()) {
      return absl::InvalidArgumentError(
          absl::StrFormat("%s: FIX names vertex %d, which no vertex or edge has", source, id));
    }
    problem.fixed.push_back(NodeId(it->second));
  }
  out.has_vertices =
      !seen.empty() && std::all_of(seen.begin(), seen.end(), [](bool b) { return b; });
  if (absl::Status s = problem.Validate(); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(source, ": ", s.message()));
  }
  if (!out.has_vertices) problem.poses = InitialSe3Poses(problem, /*odometry_first=*/true);
  return out;
}

absl::StatusOr<Se3GraphFile> ReadSe3GraphFile(const std::string& path) {
  absl::StatusOr<std::string> text = ReadTextFile(path);
  if (!text.ok()) return text.status();
  return ParseSe3Graph(*text, path);
}

std::string WriteSe3Graph(const Se3GraphFile& graph, const std::vector<Pose3>& poses) {
  std::string out;
  auto append_pose = [&out](const Pose3& p) {
    absl::StrAppendFormat(&out, " %.17g %.17g %.17g %.17g %.17g %.17g %.17g", p.t.x(), p.t.y(),
                          p.t.z(), p.q.x(), p.q.y(), p.q.z(), p.q.w());
  };
  for (size_t k = 0; k < poses.size(); ++k) {
    absl::StrAppendFormat(&out, "VERTEX_SE3:QUAT %d", graph.file_ids[k]);
    append_pose(poses[k]);
    out += "\n";
  }
  for (NodeId id : graph.problem.fixed) {
    absl::StrAppendFormat(&out, "FIX %d\n", graph.file_ids[id.value()]);
  }
  for (const Se3Edge& e : graph.problem.edges) {
    absl::StrAppendFormat(&out, "EDGE_SE3:QUAT %d %d", graph.file_ids[e.from.value()],
                          graph.file_ids[e.to.value()]);
    append_pose(e.T_from_to);
    for (int r = 0; r < 6; ++r) {
      for (int c = r; c < 6; ++c) absl::StrAppendFormat(&out, " %.17g", e.information(r, c));
    }
    out += "\n";
  }
  return out;
}

}  // namespace loopmap
