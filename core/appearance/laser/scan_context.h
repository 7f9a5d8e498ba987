// ScanContext: a Scan-Context descriptor (Kim & Kim, IROS 2018; ALGORITHMS.md
// 5.1) adapted to one planar laser scan.
//
// Grid: num_rings x num_sectors polar bins around the sensor, 0-based floor
// indexing: ring r covers ranges [r, r + 1) * max_range_m / num_rings and
// sector s covers bearings [s, s + 1) * 2 pi / num_sectors, bearings measured
// counter-clockwise from the sensor's x axis and wrapped to [0, 2 pi) with
// atan2 conventions (no NaN at the origin). Returns at or beyond max_range_m
// and readings <= 0 ("no return") are not binned.
//
// 2-D cell value (height, the 3-D value, is meaningless here), selectable:
//  - kReach (default): the fraction of the sector's beams whose return lies in
//    this ring or beyond, i.e. that travel through the bin. A column is then a
//    monotone "free-space profile" and its cosine against a column seen from a
//    point 0.5 m away degrades smoothly instead of dropping to 0 when the wall
//    crosses a ring edge; measured on intel/aces/freiburg-079 it retrieves
//    better than kHitCount (loopmap_laser_eval --cell: Recall@1/@5 intel
//    0.359/0.564 vs 0.333/0.528, aces 0.386/0.579 vs 0.333/0.561).
//  - kHitCount: the fraction of the sector's beams that end in the bin (the
//    "normalised point count" of ALGORITHMS.md 5.1).
//
// Partial coverage: a 180-degree scanner observes only half of the sectors.
// Each sector records whether any beam's bearing fell into it (`observed`),
// whatever the beam returned. Distances average only over columns observed by
// both scans, and a shift whose common observed columns are fewer than
// min_common_fraction of the query's observed columns is not a candidate, so
// an alignment cannot win by overlapping almost nothing.
//
// Distance (ALGORITHMS.md 5.1, with the partial-coverage rule above), for a
// circular shift n:
//     d_n = 1 - mean over common observed columns j, not both empty, of
//               cos(query column j, candidate column (j + n) mod N_s),
// with cos = 0 when exactly one column is empty. D = min over n; the best
// shift gives the heading of the query relative to the candidate:
//     yaw_candidate_query = T_candidate_query.theta = wrap(n* * 2 pi / N_s).
// (A world direction seen at bearing b_q by the query is seen at b_q + n* Δ by
// the candidate, so theta_q - theta_c = n* Δ.) Quantised to one sector (6
// degrees at 60 sectors); ICP refines it.
//
// Keys: the ring key (per ring, the mean cell value over observed sectors) is
// rotation invariant up to the unobserved half; the sector key (per sector,
// the mean over rings) aligns two descriptors in O(N_s^2) before a windowed
// full search.
//
// Values are immutable once made; all functions are pure and thread-safe.
#ifndef LOOPMAP_CORE_APPEARANCE_LASER_SCAN_CONTEXT_H_
#define LOOPMAP_CORE_APPEARANCE_LASER_SCAN_CONTEXT_H_

#include <cstdint>
#include <optional>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/types/span.h"

namespace loopmap {

enum class ScanContextCell { kReach, kHitCount };

struct ScanContextOptions {
  // Default 20 rings (the authors' default). More rings sharpen range detail
  // but make the descriptor less tolerant to translation.
  int num_rings = 20;
  // Default 60 sectors: 6 degrees, i.e. 6 beams of a 1-degree scanner per
  // sector. The yaw estimate is quantised to one sector.
  int num_sectors = 60;
  // Default 20 m. Indoor CARMEN logs (intel, aces, freiburg-079) see walls at
  // < 20 m for > 95 % of their returns; a larger radius spends rings on
  // sparse, noisy long returns and makes each ring coarser.
  double max_range_m = 20.0;
  ScanContextCell cell = ScanContextCell::kReach;
  // Default 0.5. See "Partial coverage" above; in (0, 1].
  double min_common_fraction = 0.5;

  // INVALID_ARGUMENT unless 1 <= num_rings <= 256, 2 <= num_sectors <= 1024,
  // max_range_m finite and > 0, 0 < min_common_fraction <= 1.
  absl::Status Validate() const;
};

struct ScanContext {
  int num_rings = 0;
  int num_sectors = 0;
  // Column-major: cells[s * num_rings + r], each in [0, 1].
  std::vector<float> cells;
  std::vector<uint8_t> observed;   // num_sectors flags.
  std::vector<float> column_norm;  // L2 norm of each column.
  std::vector<float> ring_key;     // num_rings values in [0, 1].
  std::vector<float> sector_key;   // num_sectors values in [0, 1].
  int observed_count = 0;          // Number of observed sectors.
};

// Builds the descriptor of one scan: beam i has bearing angle_min + i *
// angle_increment (radians, counter-clockwise, sensor frame) and range
// ranges[i] (metres, <= 0 = no return). INVALID_ARGUMENT for invalid options,
// a non-finite or zero angle_increment, non-finite angle_min or ranges.
absl::StatusOr<ScanContext> MakeScanContext(double angle_min, double angle_increment,
                                            absl::Span<const float> ranges,
                                            const ScanContextOptions& options);

struct ScanContextMatch {
  double distance = 1.0;                 // D in [0, 1]; 1 + 1 = 2 if no shift was admissible.
  int shift = 0;                         // n*, in [0, num_sectors).
  double yaw_candidate_query_rad = 0.0;  // wrap(n* 2 pi / N_s), see above.
  int common_columns = 0;                // Columns averaged at n*.
};

// The distance of one shift n (see above); 2.0 if fewer than
// min_common_fraction of the query's observed columns are common. Both
// descriptors must have the same grid (programmer error otherwise, aborts).
double ScanContextShiftDistance(const ScanContext& query, const ScanContext& candidate, int shift,
                                double min_common_fraction, int* common_columns = nullptr);

// D and n* over every shift, or (with search_radius) only over shifts within
// search_radius sectors of the sector-key alignment. Ties go to the smaller
// |yaw|, then the smaller shift, so the result is deterministic.
ScanContextMatch MatchScanContexts(const ScanContext& query, const ScanContext& candidate,
                                   double min_common_fraction,
                                   std::optional<int> search_radius = std::nullopt);

// The shift minimising the mean absolute sector-key difference over common
// observed sectors (same admissibility rule as the full distance).
int AlignSectorKeys(const ScanContext& query, const ScanContext& candidate,
                    double min_common_fraction);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_APPEARANCE_LASER_SCAN_CONTEXT_H_
