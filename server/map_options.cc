#include "server/map_options.h"

#include <vector>

#include "absl/strings/str_format.h"
#include "absl/strings/str_split.h"
#include "base/status_macros.h"

namespace loopmap {

absl::StatusOr<std::string> MapOptionsText(const v1::MapOptions& options) {
  switch (options.framework()) {
    case v1::LOOP_FRAMEWORK_UNSPECIFIED:
      return std::string();
    case v1::LOOP_FRAMEWORK_RANK_BASED:
      return std::string("framework=rank_based");
    case v1::LOOP_FRAMEWORK_BAYES:
      return std::string("framework=bayes");
    default:
      return absl::InvalidArgumentError(
          absl::StrFormat("options.framework: unknown value %d", options.framework()));
  }
}

absl::StatusOr<v1::MapOptions> ParseMapOptions(const std::string& text) {
  v1::MapOptions options;
  for (absl::string_view item : absl::StrSplit(text, ';', absl::SkipEmpty())) {
    const std::vector<std::string> kv = absl::StrSplit(item, absl::MaxSplits('=', 1));
    if (kv.size() == 2 && kv[0] == "framework" && kv[1] == "rank_based") {
      options.set_framework(v1::LOOP_FRAMEWORK_RANK_BASED);
    } else if (kv.size() == 2 && kv[0] == "framework" && kv[1] == "bayes") {
      options.set_framework(v1::LOOP_FRAMEWORK_BAYES);
    } else {
      return absl::DataLossError(
          absl::StrFormat("map options \"%s\": unknown item \"%s\"", text, item));
    }
  }
  return options;
}

absl::StatusOr<EngineOptions> ApplyMapOptions(const EngineOptions& base, const std::string& text) {
  LM_ASSIGN_OR_RETURN(v1::MapOptions options, ParseMapOptions(text));
  EngineOptions engine = base;
  if (options.framework() == v1::LOOP_FRAMEWORK_RANK_BASED) {
    engine.framework = LoopFramework::kRankBased;
  } else if (options.framework() == v1::LOOP_FRAMEWORK_BAYES) {
    engine.framework = LoopFramework::kBayes;
  }
  return engine;
}

}  // namespace loopmap
