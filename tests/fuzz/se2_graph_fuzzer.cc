// libFuzzer target for the 2-D pose-graph reader (client/graph_io/se2_graph_io.h):
// the bytes are a g2o / TORO file and ParseSe2Graph reads them.
//
// Invariants: never crashes, hangs or over-allocates; a refusal is
// INVALID_ARGUMENT naming the source; an accepted graph passes
// Se2Problem::Validate, has one file id per node in ascending order, and
// WriteSe2Graph in either format reads back to the same graph (the header's
// round-trip promise: 17 significant digits reproduce every number).
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

#include "absl/strings/match.h"
#include "absl/strings/str_format.h"
#include "client/graph_io/se2_graph_io.h"
#include "tests/fuzz/fuzz_check.h"

namespace {

// The first difference between two graphs, or "" when they are equal.
std::string Difference(const loopmap::Se2GraphFile& a, const loopmap::Se2GraphFile& b) {
  if (a.file_ids != b.file_ids) return "file ids";
  if (a.problem.num_nodes() != b.problem.num_nodes()) return "node count";
  if (a.problem.edges.size() != b.problem.edges.size()) return "edge count";
  if (a.problem.fixed != b.problem.fixed) return "fixed nodes";
  for (int k = 0; k < a.problem.num_nodes(); ++k) {
    const loopmap::Pose2& p = a.problem.poses[k];
    const loopmap::Pose2& q = b.problem.poses[k];
    if (p.x != q.x || p.y != q.y || p.theta != q.theta) {
      return absl::StrFormat("pose %d: (%.17g %.17g %.17g) vs (%.17g %.17g %.17g)", k, p.x, p.y,
                             p.theta, q.x, q.y, q.theta);
    }
  }
  for (size_t e = 0; e < a.problem.edges.size(); ++e) {
    const loopmap::Se2Edge& x = a.problem.edges[e];
    const loopmap::Se2Edge& y = b.problem.edges[e];
    if (x.from != y.from || x.to != y.to || x.kind != y.kind) {
      return absl::StrFormat("edge %d's nodes or kind", e);
    }
    if (x.T_from_to.x != y.T_from_to.x || x.T_from_to.y != y.T_from_to.y ||
        x.T_from_to.theta != y.T_from_to.theta) {
      return absl::StrFormat("edge %d's measurement", e);
    }
    if (x.information != y.information) return absl::StrFormat("edge %d's information", e);
  }
  return "";
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  absl::StatusOr<loopmap::Se2GraphFile> graph = loopmap::ParseSe2Graph(text, "fuzz.g2o");
  if (!graph.ok()) {
    CHECK_INVARIANT(graph.status().code() == absl::StatusCode::kInvalidArgument);
    CHECK_INVARIANT(absl::StrContains(graph.status().message(), "fuzz.g2o"));
    return 0;
  }
  CHECK_INVARIANT(graph->problem.Validate().ok());
  CHECK_INVARIANT(static_cast<int>(graph->file_ids.size()) == graph->problem.num_nodes());
  for (size_t k = 1; k < graph->file_ids.size(); ++k) {
    CHECK_INVARIANT(graph->file_ids[k] > graph->file_ids[k - 1]);
  }
  for (const loopmap::Se2FileFormat format :
       {loopmap::Se2FileFormat::kG2o, loopmap::Se2FileFormat::kToro}) {
    const std::string written = loopmap::WriteSe2Graph(*graph, graph->problem.poses, format);
    absl::StatusOr<loopmap::Se2GraphFile> again = loopmap::ParseSe2Graph(written, "written");
    CHECK_INVARIANT(again.ok());
    const std::string difference = Difference(*graph, *again);
    if (!difference.empty()) std::fprintf(stderr, "round trip changed %s\n", difference.c_str());
    CHECK_INVARIANT(difference.empty());
  }
  return 0;
}
