#include "client/graph_io/se2_graph_io.h"

#include <algorithm>
#include <fstream>
#include <sstream>

#include "absl/container/flat_hash_map.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "client/graph_io/graph_file_parsing.h"
#include "core/graph/optimizer/se2_initialization.h"

namespace loopmap {
namespace {

using graph_io_internal::DenseIds;
using graph_io_internal::LineError;
using graph_io_internal::MakeDenseIds;
using graph_io_internal::ParseFields;
using graph_io_internal::ParseFixLine;

struct RawVertex {
  int64_t id;
  Pose2 pose;
};
struct RawEdge {
  int64_t from, to;
  Pose2 T_from_to;
  Eigen::Matrix3d information;
};

Eigen::Matrix3d Symmetric(double xx, double xy, double xt, double yy, double yt, double tt) {
  Eigen::Matrix3d m;
  m << xx, xy, xt, xy, yy, yt, xt, yt, tt;
  return m;
}

}  // namespace

absl::StatusOr<std::string> ReadTextFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat(path, ": cannot open"));
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) return absl::UnavailableError(absl::StrCat(path, ": read failed"));
  return buffer.str();
}

absl::StatusOr<Se2GraphFile> ParseSe2Graph(std::string_view text_std, std::string_view source_std) {
  const absl::string_view text(text_std.data(), text_std.size());
  const absl::string_view source(source_std.data(), source_std.size());
  std::vector<RawVertex> vertices;
  std::vector<RawEdge> edges;
  std::vector<int64_t> fixed_ids;
  std::vector<int64_t> ints;
  std::vector<double> d;
  int line_number = 0;
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    ++line_number;
    std::vector<absl::string_view> tokens =
        absl::StrSplit(line, absl::ByAnyChar(" \t\r"), absl::SkipEmpty());
    if (tokens.empty() || tokens[0].front() == '#') continue;
    const absl::string_view tag = tokens[0];
    if (tag == "VERTEX_SE2" || tag == "VERTEX2") {
      if (absl::Status s = ParseFields(tokens, 1, 3, ints, d, source, line_number); !s.ok()) {
        return s;
      }
      vertices.push_back({ints[0], {d[0], d[1], d[2]}});
    } else if (tag == "EDGE_SE2" || tag == "EDGE2") {
      if (absl::Status s = ParseFields(tokens, 2, 9, ints, d, source, line_number); !s.ok()) {
        return s;
      }
      RawEdge e{ints[0], ints[1], {d[0], d[1], d[2]}, {}};
      e.information = tag == "EDGE_SE2" ? Symmetric(d[3], d[4], d[5], d[6], d[7], d[8])
                                        // TORO: xx xy yy tt xt yt.
                                        : Symmetric(d[3], d[4], d[7], d[5], d[8], d[6]);
      if (e.from == e.to) {
        return LineError(source, line_number,
                         absl::StrFormat("%s joins vertex %d to itself", tag, e.from));
      }
      edges.push_back(e);
    } else if (tag == "FIX") {
      if (absl::Status st = ParseFixLine(tokens, source, line_number, fixed_ids); !st.ok()) {
        return st;
      }
    } else {
      return LineError(source, line_number,
                       absl::StrFormat("unknown tag \"%s\" in a 2-D graph file", tag));
    }
  }

  std::vector<int64_t> vertex_ids;
  for (const RawVertex& v : vertices) vertex_ids.push_back(v.id);
  std::vector<std::pair<int64_t, int64_t>> edge_ends;
  for (const RawEdge& e : edges) edge_ends.push_back({e.from, e.to});
  DenseIds ids = MakeDenseIds(vertex_ids, edge_ends);
  Se2GraphFile out;
  out.file_ids = std::move(ids.file_ids);
  absl::flat_hash_map<int64_t, int64_t>& dense = ids.dense;

  Se2Problem& problem = out.problem;
  problem.poses.assign(out.file_ids.size(), Pose2{});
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
  problem.edges.reserve(edges.size());
  for (const RawEdge& e : edges) {
    problem.edges.push_back({NodeId(dense[e.from]), NodeId(dense[e.to]),
                             e.to == e.from + 1 ? EdgeKind::kOdometry : EdgeKind::kLoop,
                             e.T_from_to, e.information});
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
  if (!out.has_vertices && !problem.poses.empty()) {
    problem.poses = InitialSe2Poses(problem, Se2Initialization::kOdometry);
  }
  return out;
}

absl::StatusOr<Se2GraphFile> ReadSe2GraphFile(const std::string& path) {
  absl::StatusOr<std::string> text = ReadTextFile(path);
  if (!text.ok()) return text.status();
  return ParseSe2Graph(*text, path);
}

std::string WriteSe2Graph(const Se2GraphFile& graph, const std::vector<Pose2>& poses,
                          Se2FileFormat format) {
  const bool g2o = format == Se2FileFormat::kG2o;
  std::string out;
  for (size_t k = 0; k < poses.size(); ++k) {
    absl::StrAppendFormat(&out, "%s %d %.17g %.17g %.17g\n", g2o ? "VERTEX_SE2" : "VERTEX2",
                          graph.file_ids[k], poses[k].x, poses[k].y, poses[k].theta);
  }
  // TORO has no gauge line of its own; FIX in either vocabulary keeps it.
  for (NodeId id : graph.problem.fixed) {
    absl::StrAppendFormat(&out, "FIX %d\n", graph.file_ids[id.value()]);
  }
  for (const Se2Edge& e : graph.problem.edges) {
    const Eigen::Matrix3d& I = e.information;
    absl::StrAppendFormat(&out, "%s %d %d %.17g %.17g %.17g", g2o ? "EDGE_SE2" : "EDGE2",
                          graph.file_ids[e.from.value()], graph.file_ids[e.to.value()],
                          e.T_from_to.x, e.T_from_to.y, e.T_from_to.theta);
    if (g2o) {
      absl::StrAppendFormat(&out, " %.17g %.17g %.17g %.17g %.17g %.17g\n", I(0, 0), I(0, 1),
                            I(0, 2), I(1, 1), I(1, 2), I(2, 2));
    } else {
      absl::StrAppendFormat(&out, " %.17g %.17g %.17g %.17g %.17g %.17g\n", I(0, 0), I(0, 1),
                            I(1, 1), I(2, 2), I(0, 2), I(1, 2));
    }
  }
  return out;
}

absl::Status WriteSe2GraphFile(const std::string& path, const Se2GraphFile& graph,
                               const std::vector<Pose2>& poses, Se2FileFormat format) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return absl::UnavailableError(absl::StrCat(path, ": cannot open for writing"));
  out << WriteSe2Graph(graph, poses, format);
  out.close();
  if (!out) return absl::UnavailableError(absl::StrCat(path, ": write failed"));
  return absl::OkStatus();
}

}  // namespace loopmap
