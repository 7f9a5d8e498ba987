// ReadWholeGraph: every node (and edge) of a map at one version, read
// through MapStore::ReadGraph page by page. Every page after the first reads
// the version the first one resolved, so a commit in between cannot mix two
// versions into one graph. For readers that need the whole graph at once (a
// diff, a replay); a client streaming a graph pages it itself.
#ifndef LOOPMAP_STORAGE_WHOLE_GRAPH_READ_H_
#define LOOPMAP_STORAGE_WHOLE_GRAPH_READ_H_

#include "absl/status/statusor.h"
#include "storage/map_store.h"

namespace loopmap {

struct WholeGraphReadOptions {
  // Nodes and edges per ReadGraph call: bounds what one store read holds
  // besides the result.
  int page_size = 10000;
  bool with_edges = true;
};

// The graph at `version` (invalid: head) in one page: more_nodes and
// more_edges are false. INVALID_ARGUMENT for a page_size < 1.
absl::StatusOr<GraphPage> ReadWholeGraph(MapStore& store, MapId map, VersionId version,
                                         const WholeGraphReadOptions& options);

}  // namespace loopmap

#endif  // LOOPMAP_STORAGE_WHOLE_GRAPH_READ_H_
