#include "client/graph_io/graph_file_parsing.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"

namespace loopmap::graph_io_internal {

absl::Status LineError(absl::string_view source, int line, absl::string_view what) {
  return absl::InvalidArgumentError(absl::StrCat(source, ":", line, ": ", what));
}

absl::Status ParseFields(const std::vector<absl::string_view>& tokens, int ints, int doubles,
                         std::vector<int64_t>& i_out, std::vector<double>& d_out,
                         absl::string_view source, int line) {
  const int want = ints + doubles;
  if (static_cast<int>(tokens.size()) - 1 != want) {
    return LineError(source, line,
                     absl::StrFormat("%s expects %d fields, got %d", tokens[0], want,
                                     static_cast<int>(tokens.size()) - 1));
  }
  i_out.resize(ints);
  d_out.resize(doubles);
  for (int k = 0; k < ints; ++k) {
    if (!absl::SimpleAtoi(tokens[1 + k], &i_out[k]) || i_out[k] < 0) {
      return LineError(source, line,
                       absl::StrFormat("%s field %d \"%s\" is not a non-negative id", tokens[0],
                                       k + 1, tokens[1 + k]));
    }
  }
  for (int k = 0; k < doubles; ++k) {
    if (!absl::SimpleAtod(tokens[1 + ints + k], &d_out[k]) || !std::isfinite(d_out[k])) {
      return LineError(source, line,
                       absl::StrFormat("%s field %d \"%s\" is not a finite number", tokens[0],
                                       ints + k + 1, tokens[1 + ints + k]));
    }
  }
  return absl::OkStatus();
}

absl::Status ParseFixLine(const std::vector<absl::string_view>& tokens, absl::string_view source,
                          int line, std::vector<int64_t>& fixed_ids) {
  if (tokens.size() < 2) return LineError(source, line, "FIX names no vertex");
  for (size_t k = 1; k < tokens.size(); ++k) {
    int64_t id;
    if (!absl::SimpleAtoi(tokens[k], &id)) {
      return LineError(source, line, absl::StrFormat("FIX field \"%s\" is not an id", tokens[k]));
    }
    fixed_ids.push_back(id);
  }
  return absl::OkStatus();
}

DenseIds MakeDenseIds(const std::vector<int64_t>& vertex_ids,
                      const std::vector<std::pair<int64_t, int64_t>>& edge_ends) {
  DenseIds out;
  out.file_ids = vertex_ids;
  for (const auto& [from, to] : edge_ends) {
    out.file_ids.push_back(from);
    out.file_ids.push_back(to);
  }
  std::sort(out.file_ids.begin(), out.file_ids.end());
  out.file_ids.erase(std::unique(out.file_ids.begin(), out.file_ids.end()), out.file_ids.end());
  out.dense.reserve(out.file_ids.size());
  for (size_t k = 0; k < out.file_ids.size(); ++k) {
    out.dense[out.file_ids[k]] = static_cast<int64_t>(k);
  }
  return out;
}

}  // namespace loopmap::graph_io_internal
