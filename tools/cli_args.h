// CliArgs: the loopmap CLI's argument list: positional words and --flags
// (`--name value`, or `--name` alone for booleans listed as switches).
#ifndef LOOPMAP_TOOLS_CLI_ARGS_H_
#define LOOPMAP_TOOLS_CLI_ARGS_H_

#include <optional>
#include <set>
#include <string>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "absl/status/statusor.h"

namespace loopmap {

class CliArgs {
 public:
  // `switches` are flags that take no value (e.g. "json").
  static absl::StatusOr<CliArgs> Parse(const std::vector<std::string>& argv,
                                       const std::set<std::string>& switches);

  const std::vector<std::string>& positional() const { return positional_; }
  // The same arguments without the first n positional words (the command).
  CliArgs Shift(size_t n) const;
  bool has(const std::string& flag) const { return flags_.contains(flag); }
  std::optional<std::string> get(const std::string& flag) const;
  // INVALID_ARGUMENT naming the flag when it is missing.
  absl::StatusOr<std::string> required(const std::string& flag) const;
  absl::StatusOr<int64_t> integer(const std::string& flag, int64_t fallback) const;
  // INVALID_ARGUMENT for any flag not in `known`, so typos do not pass silently.
  absl::Status OnlyKnown(const std::set<std::string>& known) const;

 private:
  std::vector<std::string> positional_;
  absl::flat_hash_map<std::string, std::string> flags_;
};

}  // namespace loopmap

#endif  // LOOPMAP_TOOLS_CLI_ARGS_H_
