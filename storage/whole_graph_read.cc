#include "storage/whole_graph_read.h"

#include <iterator>
#include <utility>

#include "absl/strings/str_cat.h"
#include "base/status_macros.h"

namespace loopmap {

absl::StatusOr<GraphPage> ReadWholeGraph(MapStore& store, MapId map, VersionId version,
                                         const WholeGraphReadOptions& options) {
  if (options.page_size < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("WholeGraphReadOptions.page_size must be >= 1, got ", options.page_size));
  }
  GraphPageRequest request;
  request.version = version;
  request.with_edges = options.with_edges;
  request.limit = options.page_size;
  GraphPage whole;
  for (bool first = true;; first = false) {
    LM_ASSIGN_OR_RETURN(GraphPage page, store.ReadGraph(map, request));
    if (first) whole.version = page.version;
    request.version = page.version;
    if (!page.nodes.empty()) request.after_node = page.nodes.back().id;
    if (!page.edges.empty()) request.after_edge = page.edges.back().edge_id;
    whole.nodes.insert(whole.nodes.end(), std::make_move_iterator(page.nodes.begin()),
                       std::make_move_iterator(page.nodes.end()));
    whole.edges.insert(whole.edges.end(), std::make_move_iterator(page.edges.begin()),
                       std::make_move_iterator(page.edges.end()));
    if (!page.more_nodes && !page.more_edges) return whole;
  }
}

}  // namespace loopmap
