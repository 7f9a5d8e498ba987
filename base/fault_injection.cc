#include "base/fault_injection.h"

#include <array>
#include <utility>

namespace loopmap {
namespace {

constexpr std::array<std::pair<FaultPoint, std::string_view>, 3> kNames = {{
    {FaultPoint::kBeforeCommit, "before_commit"},
    {FaultPoint::kAfterCommit, "after_commit"},
    {FaultPoint::kRestorationComputed, "restoration_computed"},
}};

}  // namespace

std::string_view FaultPointName(FaultPoint point) {
  for (const auto& [p, name] : kNames) {
    if (p == point) return name;
  }
  return "unknown";
}

std::optional<FaultPoint> FaultPointFromName(std::string_view name) {
  for (const auto& [p, n] : kNames) {
    if (n == name) return p;
  }
  return std::nullopt;
}

}  // namespace loopmap
