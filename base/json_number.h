// Numbers and text for the JSON reports that the benchmarks (bench/) and the
// evaluations (client/image_eval, client/datasets, client/sim) print. The
// reports are built as nlohmann::ordered_json, which keeps each object's keys
// in the order they were written.
//
// JsonNumber: JSON has no NaN or infinity, so a non-finite double is written
// as null, explicitly: a rate over a zero denominator or a statistic of an
// empty sample then reads as "no value", never as a number, and the tree
// holds the same null its text shows (nlohmann itself would keep the NaN in
// the tree and print it as null). A finite double stays a number, printed
// shortest round-trip. Stored data follows another rule: the audit
// thresholds must read back exactly, so storage/audit_thresholds_json.cc
// writes "NaN" / "Infinity" as strings.
//
// DumpJson: the report's text, one line (indent < 0) or pretty-printed with
// `indent` spaces. Strings are escaped by nlohmann; bytes that are not UTF-8
// (a file name, a message from outside) become U+FFFD instead of throwing.
//
// Header only: a target that includes it links nlohmann_json::nlohmann_json.
// Pure functions, safe from any thread.
#ifndef LOOPMAP_BASE_JSON_NUMBER_H_
#define LOOPMAP_BASE_JSON_NUMBER_H_

#include <cmath>
#include <string>

#include "nlohmann/json.hpp"

namespace loopmap {

// `value` as a JSON number, or null if it is NaN or infinite.
inline nlohmann::ordered_json JsonNumber(double value) {
  if (!std::isfinite(value)) return nullptr;
  return value;
}

// `json` as text: one line when `indent` < 0, else `indent` spaces a level.
inline std::string DumpJson(const nlohmann::ordered_json& json, int indent = -1) {
  return json.dump(indent, ' ', /*ensure_ascii=*/false,
                   nlohmann::ordered_json::error_handler_t::replace);
}

}  // namespace loopmap

#endif  // LOOPMAP_BASE_JSON_NUMBER_H_
