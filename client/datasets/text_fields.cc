#include "client/datasets/text_fields.h"

#include <cmath>

#include "absl/status/status.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"

namespace loopmap::datasets_internal {

std::string Where(const std::string& name, int64_t line) { return absl::StrCat(name, ":", line); }

absl::StatusOr<double> Number(absl::string_view token, const std::string& name, int64_t line,
                              absl::string_view field) {
  double v = 0.0;
  if (!absl::SimpleAtod(token, &v) || !std::isfinite(v)) {
    return absl::InvalidArgumentError(
        absl::StrCat(Where(name, line), ": ", field, " '", token, "' is not a finite number"));
  }
  return v;
}

}  // namespace loopmap::datasets_internal
