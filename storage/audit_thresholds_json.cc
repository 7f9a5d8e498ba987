#include "storage/audit_thresholds_json.h"

#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "nlohmann/json.hpp"

namespace loopmap {

namespace {

nlohmann::ordered_json ToJson(double value) {
  if (std::isnan(value)) return "NaN";
  if (std::isinf(value)) return value > 0 ? "Infinity" : "-Infinity";
  return value;
}

std::optional<double> NonFinite(const std::string& text) {
  if (text == "NaN") return std::numeric_limits<double>::quiet_NaN();
  if (text == "Infinity") return std::numeric_limits<double>::infinity();
  if (text == "-Infinity") return -std::numeric_limits<double>::infinity();
  return std::nullopt;
}

}  // namespace

std::string EncodeThresholdsJson(const std::vector<AuditThreshold>& thresholds) {
  nlohmann::ordered_json object = nlohmann::ordered_json::object();
  for (const AuditThreshold& threshold : thresholds) {
    std::visit(
        [&](auto value) {
          if constexpr (std::is_same_v<decltype(value), double>) {
            object[threshold.name] = ToJson(value);
          } else {
            object[threshold.name] = value;
          }
        },
        threshold.value);
  }
  return object.dump();
}

absl::StatusOr<std::vector<AuditThreshold>> DecodeThresholdsJson(std::string_view text) {
  std::vector<AuditThreshold> thresholds;
  if (text.empty()) return thresholds;
  const nlohmann::ordered_json object = nlohmann::ordered_json::parse(text, nullptr, false);
  if (!object.is_object()) {
    return absl::DataLossError(
        absl::StrCat("thresholds are not a JSON object: ", std::string(text)));
  }
  for (const auto& [name, value] : object.items()) {
    AuditThreshold& threshold = thresholds.emplace_back();
    threshold.name = name;
    if (value.is_boolean()) {
      threshold.value = value.get<bool>();
    } else if (value.is_number_integer()) {
      threshold.value = value.get<int64_t>();
    } else if (value.is_number()) {
      threshold.value = value.get<double>();
    } else if (std::optional<double> special =
                   value.is_string() ? NonFinite(value.get<std::string>()) : std::nullopt) {
      threshold.value = *special;
    } else {
      return absl::DataLossError(
          absl::StrCat("threshold \"", name, "\" is not a number or a boolean: ", value.dump()));
    }
  }
  return thresholds;
}

}  // namespace loopmap
