#include "server/map_options.h"

#include <cstdint>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "base/status_macros.h"

namespace loopmap {

namespace {

// Above this a request is surely a unit error, not a graph file.
constexpr uint32_t kMaxProposedLoopsPerKeyframe = 1000;

}  // namespace

absl::StatusOr<std::string> MapOptionsText(const v1::MapOptions& options) {
  std::vector<std::string> items;
  switch (options.framework()) {
    case v1::LOOP_FRAMEWORK_UNSPECIFIED:
      break;
    case v1::LOOP_FRAMEWORK_RANK_BASED:
      items.push_back("framework=rank_based");
      break;
    case v1::LOOP_FRAMEWORK_BAYES:
      items.push_back("framework=bayes");
      break;
    default:
      return absl::InvalidArgumentError(
          absl::StrFormat("options.framework: unknown value %d", options.framework()));
  }
  if (options.proposed_loops_per_keyframe() > kMaxProposedLoopsPerKeyframe) {
    return absl::InvalidArgumentError(
        absl::StrFormat("options.proposed_loops_per_keyframe: %d is above %d",
                        options.proposed_loops_per_keyframe(), kMaxProposedLoopsPerKeyframe));
  }
  if (options.proposed_loops_per_keyframe() > 0) {
    items.push_back(
        absl::StrCat("proposed_loops_per_keyframe=", options.proposed_loops_per_keyframe()));
  }
  return absl::StrJoin(items, ";");
}

absl::StatusOr<v1::MapOptions> ParseMapOptions(const std::string& text) {
  v1::MapOptions options;
  for (absl::string_view item : absl::StrSplit(text, ';', absl::SkipEmpty())) {
    const std::vector<std::string> kv = absl::StrSplit(item, absl::MaxSplits('=', 1));
    if (kv.size() == 2 && kv[0] == "framework" && kv[1] == "rank_based") {
      options.set_framework(v1::LOOP_FRAMEWORK_RANK_BASED);
    } else if (kv.size() == 2 && kv[0] == "framework" && kv[1] == "bayes") {
      options.set_framework(v1::LOOP_FRAMEWORK_BAYES);
    } else if (uint32_t n = 0; kv.size() == 2 && kv[0] == "proposed_loops_per_keyframe" &&
                               absl::SimpleAtoi(kv[1], &n) && n >= 1 &&
                               n <= kMaxProposedLoopsPerKeyframe) {
      options.set_proposed_loops_per_keyframe(n);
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
  if (options.proposed_loops_per_keyframe() > 0) {
    engine.proposed_loops.max_accepted_per_keyframe =
        static_cast<int>(options.proposed_loops_per_keyframe());
  }
  return engine;
}

}  // namespace loopmap
