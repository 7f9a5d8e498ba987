// Parsing pieces shared by the 2-D and 3-D pose-graph file readers: errors
// that name file and line, fixed-arity numeric fields, FIX lines, and the
// mapping of a file's vertex ids onto dense node ids.
#ifndef LOOPMAP_CLIENT_GRAPH_IO_GRAPH_FILE_PARSING_H_
#define LOOPMAP_CLIENT_GRAPH_IO_GRAPH_FILE_PARSING_H_

#include <cstdint>
#include <utility>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "absl/status/status.h"
#include "absl/strings/string_view.h"

namespace loopmap::graph_io_internal {

absl::Status LineError(absl::string_view source, int line, absl::string_view what);

// Parses tokens[1..] as exactly `ints` non-negative ids then `doubles` finite
// numbers.
absl::Status ParseFields(const std::vector<absl::string_view>& tokens, int ints, int doubles,
                         std::vector<int64_t>& i_out, std::vector<double>& d_out,
                         absl::string_view source, int line);

// Appends the ids of a `FIX id...` line.
absl::Status ParseFixLine(const std::vector<absl::string_view>& tokens, absl::string_view source,
                          int line, std::vector<int64_t>& fixed_ids);

// Every id that appears (vertices first or not), sorted and unique, and the
// dense node index of each.
struct DenseIds {
  std::vector<int64_t> file_ids;
  absl::flat_hash_map<int64_t, int64_t> dense;
};
DenseIds MakeDenseIds(const std::vector<int64_t>& vertex_ids,
                      const std::vector<std::pair<int64_t, int64_t>>& edge_ends);

}  // namespace loopmap::graph_io_internal

#endif  // LOOPMAP_CLIENT_GRAPH_IO_GRAPH_FILE_PARSING_H_
