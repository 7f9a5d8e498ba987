#include "core/appearance/laser/scan_context.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <numbers>

#include "absl/strings/str_cat.h"
#include "core/types.h"

namespace loopmap {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kNoShift = 2.0;

void CheckSameGrid(const ScanContext& a, const ScanContext& b) {
  if (a.num_rings != b.num_rings || a.num_sectors != b.num_sectors ||
      a.cells.size() != static_cast<size_t>(a.num_rings) * a.num_sectors) {
    std::fprintf(stderr, "ScanContext grids differ: %dx%d vs %dx%d\n", a.num_rings, a.num_sectors,
                 b.num_rings, b.num_sectors);
    std::abort();
  }
}

int MinCommon(const ScanContext& query, double min_common_fraction) {
  return std::max(1, static_cast<int>(std::ceil(min_common_fraction * query.observed_count)));
}

}  // namespace

absl::Status ScanContextOptions::Validate() const {
  if (num_rings < 1 || num_rings > 256 || num_sectors < 2 || num_sectors > 1024 ||
      !(std::isfinite(max_range_m) && max_range_m > 0.0) ||
      !(min_common_fraction > 0.0 && min_common_fraction <= 1.0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("invalid ScanContextOptions: num_rings ", num_rings, " (1..256), num_sectors ",
                     num_sectors, " (2..1024), max_range_m ", max_range_m,
                     " (> 0), min_common_fraction ", min_common_fraction, " ((0, 1])"));
  }
  return absl::OkStatus();
}

absl::StatusOr<ScanContext> MakeScanContext(double angle_min, double angle_increment,
                                            absl::Span<const float> ranges,
                                            const ScanContextOptions& options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  if (!std::isfinite(angle_min) || !std::isfinite(angle_increment) || angle_increment == 0.0) {
    return absl::InvalidArgumentError(absl::StrCat("scan angles must be finite with a non-zero ",
                                                   "increment, got angle_min ", angle_min,
                                                   " angle_increment ", angle_increment));
  }
  const int nr = options.num_rings, ns = options.num_sectors;
  ScanContext sc;
  sc.num_rings = nr;
  sc.num_sectors = ns;
  sc.cells.assign(static_cast<size_t>(nr) * ns, 0.f);
  sc.observed.assign(ns, 0);
  std::vector<int> beams(ns, 0);
  const double ring_width = options.max_range_m / nr;
  for (size_t i = 0; i < ranges.size(); ++i) {
    const float r = ranges[i];
    if (!std::isfinite(r)) {
      return absl::InvalidArgumentError(absl::StrCat("scan range ", i, " is not finite"));
    }
    const double bearing = angle_min + static_cast<double>(i) * angle_increment;
    // atan2 of the unit direction: the bearing wrapped to [0, 2 pi) without
    // special cases at the origin.
    double a = std::atan2(std::sin(bearing), std::cos(bearing));
    if (a < 0.0) a += kTwoPi;
    const int s = std::min(ns - 1, static_cast<int>(std::floor(a / kTwoPi * ns)));
    sc.observed[s] = 1;
    ++beams[s];
    if (r <= 0.f || r >= options.max_range_m) continue;
    const int ring = std::min(nr - 1, static_cast<int>(std::floor(r / ring_width)));
    float* column = &sc.cells[static_cast<size_t>(s) * nr];
    if (options.cell == ScanContextCell::kReach) {
      for (int k = 0; k <= ring; ++k) column[k] += 1.f;
    } else {
      column[ring] += 1.f;
    }
  }
  sc.column_norm.assign(ns, 0.f);
  sc.sector_key.assign(ns, 0.f);
  sc.ring_key.assign(nr, 0.f);
  for (int s = 0; s < ns; ++s) {
    if (!sc.observed[s]) continue;
    ++sc.observed_count;
    float* column = &sc.cells[static_cast<size_t>(s) * nr];
    double norm2 = 0.0, sum = 0.0;
    for (int r = 0; r < nr; ++r) {
      column[r] /= static_cast<float>(beams[s]);
      norm2 += column[r] * column[r];
      sum += column[r];
      sc.ring_key[r] += column[r];
    }
    sc.column_norm[s] = static_cast<float>(std::sqrt(norm2));
    sc.sector_key[s] = static_cast<float>(sum / nr);
  }
  if (sc.observed_count > 0) {
    for (float& v : sc.ring_key) v /= static_cast<float>(sc.observed_count);
  }
  return sc;
}

double ScanContextShiftDistance(const ScanContext& query, const ScanContext& candidate, int shift,
                                double min_common_fraction, int* common_columns) {
  CheckSameGrid(query, candidate);
  const int nr = query.num_rings, ns = query.num_sectors;
  shift = ((shift % ns) + ns) % ns;
  int common = 0, counted = 0;
  double sum_cos = 0.0;
  for (int j = 0; j < ns; ++j) {
    const int c = j + shift < ns ? j + shift : j + shift - ns;
    if (!query.observed[j] || !candidate.observed[c]) continue;
    ++common;
    const float nq = query.column_norm[j], nc = candidate.column_norm[c];
    if (nq == 0.f && nc == 0.f) continue;
    ++counted;
    if (nq == 0.f || nc == 0.f) continue;
    const float* a = &query.cells[static_cast<size_t>(j) * nr];
    const float* b = &candidate.cells[static_cast<size_t>(c) * nr];
    float dot = 0.f;
    for (int r = 0; r < nr; ++r) dot += a[r] * b[r];
    sum_cos += dot / (nq * nc);
  }
  if (common_columns != nullptr) *common_columns = common;
  if (common < MinCommon(query, min_common_fraction)) return kNoShift;
  if (counted == 0) return 1.0;
  return 1.0 - sum_cos / counted;
}

int AlignSectorKeys(const ScanContext& query, const ScanContext& candidate,
                    double min_common_fraction) {
  CheckSameGrid(query, candidate);
  const int ns = query.num_sectors;
  const int min_common = MinCommon(query, min_common_fraction);
  int best_shift = 0;
  double best = std::numeric_limits<double>::infinity();
  for (int n = 0; n < ns; ++n) {
    int common = 0;
    double sum = 0.0;
    for (int j = 0; j < ns; ++j) {
      const int c = (j + n) % ns;
      if (!query.observed[j] || !candidate.observed[c]) continue;
      ++common;
      sum += std::abs(query.sector_key[j] - candidate.sector_key[c]);
    }
    if (common < min_common) continue;
    const double d = sum / common;
    if (d < best) {
      best = d;
      best_shift = n;
    }
  }
  return best_shift;
}

ScanContextMatch MatchScanContexts(const ScanContext& query, const ScanContext& candidate,
                                   double min_common_fraction, std::optional<int> search_radius) {
  const int ns = query.num_sectors;
  auto yaw_of = [ns](int n) { return WrapAngle(n * kTwoPi / ns); };
  ScanContextMatch best;
  best.distance = kNoShift;
  auto consider = [&](int n) {
    n = ((n % ns) + ns) % ns;
    int common = 0;
    const double d = ScanContextShiftDistance(query, candidate, n, min_common_fraction, &common);
    const double yaw = yaw_of(n);
    const bool better =
        d < best.distance ||
        (d == best.distance &&
         (std::abs(yaw) < std::abs(best.yaw_candidate_query_rad) ||
          (std::abs(yaw) == std::abs(best.yaw_candidate_query_rad) && n < best.shift)));
    if (better && d < kNoShift) {
      best = {d, n, yaw, common};
    }
  };
  if (!search_radius || *search_radius < 0 || 2 * *search_radius + 1 >= ns) {
    for (int n = 0; n < ns; ++n) consider(n);
  } else {
    const int center = AlignSectorKeys(query, candidate, min_common_fraction);
    for (int dn = -*search_radius; dn <= *search_radius; ++dn) consider(center + dn);
  }
  return best;
}

}  // namespace loopmap
