#include "core/graph/variance_model.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"

namespace loopmap {

absl::Status VarianceModelOptions::Validate() const {
  if (!std::isfinite(growth_per_metre) || growth_per_metre < 0.0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "VarianceModelOptions.growth_per_metre must be finite and >= 0, got ", growth_per_metre));
  }
  if (!std::isfinite(min_edge_variance) || min_edge_variance <= 0.0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "VarianceModelOptions.min_edge_variance must be finite and > 0, got ", min_edge_variance));
  }
  return absl::OkStatus();
}

double NextNodeVariance(double previous_variance, double distance_travelled_m,
                        const VarianceModelOptions& options) {
  return previous_variance + options.growth_per_metre * std::abs(distance_travelled_m);
}

double OdometryEdgeVariance(double distance_m, const VarianceModelOptions& options) {
  return std::max(options.growth_per_metre * std::abs(distance_m), options.min_edge_variance);
}

}  // namespace loopmap
