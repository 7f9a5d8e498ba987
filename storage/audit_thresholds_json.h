// The thresholds of an audited candidate (CandidateAudit::thresholds) as the
// JSON object the store keeps and the wire carries, in the options' order:
// {"top_s":10,"max_appearance_score":0.5,"gate_on_both_variances":true}.
// Integers, doubles and booleans keep their type both ways; a non-finite
// double, which JSON cannot spell, is the string "Infinity", "-Infinity" or
// "NaN". Pure functions.
#ifndef LOOPMAP_STORAGE_AUDIT_THRESHOLDS_JSON_H_
#define LOOPMAP_STORAGE_AUDIT_THRESHOLDS_JSON_H_

#include <string>
#include <string_view>
#include <vector>

#include "absl/status/statusor.h"
#include "core/map_edit.h"

namespace loopmap {

std::string EncodeThresholdsJson(const std::vector<AuditThreshold>& thresholds);

// "" is no thresholds. DATA_LOSS for text that is not such an object.
absl::StatusOr<std::vector<AuditThreshold>> DecodeThresholdsJson(std::string_view text);

}  // namespace loopmap

#endif  // LOOPMAP_STORAGE_AUDIT_THRESHOLDS_JSON_H_
