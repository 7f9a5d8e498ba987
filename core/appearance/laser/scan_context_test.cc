#include "core/appearance/laser/scan_context.h"

#include <cmath>
#include <numbers>
#include <vector>

#include "core/appearance/laser/testing/synthetic_scans.h"
#include "gtest/gtest.h"

namespace loopmap {
namespace {

using testing::IrregularRoom;
using testing::RayCast;
using testing::SyntheticScan;

constexpr double kPi = std::numbers::pi;

ScanContext Make(const SyntheticScan& s, ScanContextOptions options = {}) {
  absl::StatusOr<ScanContext> sc =
      MakeScanContext(s.angle_min, s.angle_increment, s.ranges, options);
  EXPECT_TRUE(sc.ok()) << sc.status();
  return *sc;
}

TEST(ScanContextTest, BinEdgesUseZeroBasedFloor) {
  ScanContextOptions options;
  options.num_rings = 4;
  options.num_sectors = 4;
  options.max_range_m = 4.0;
  options.cell = ScanContextCell::kHitCount;
  // Bearings 0 and pi/2 exactly sit on sector edges: they belong to sectors 0
  // and 1. Range 1.0 is the first value of ring 1; 3.999 is ring 3; 4.0 is
  // out of range.
  absl::StatusOr<ScanContext> sc = MakeScanContext(0.0, kPi / 2, {1.0f, 3.999f, 4.0f}, options);
  ASSERT_TRUE(sc.ok()) << sc.status();
  EXPECT_EQ(sc->observed, (std::vector<uint8_t>{1, 1, 1, 0}));
  EXPECT_EQ(sc->cells[0 * 4 + 1], 1.f);
  EXPECT_EQ(sc->cells[1 * 4 + 3], 1.f);
  for (int r = 0; r < 4; ++r) EXPECT_EQ(sc->cells[2 * 4 + r], 0.f) << r;
  EXPECT_EQ(sc->observed_count, 3);
}

TEST(ScanContextTest, NegativeBearingsWrapIntoTheUpperSectors) {
  ScanContextOptions options;
  options.num_sectors = 4;
  absl::StatusOr<ScanContext> sc = MakeScanContext(-0.1, 1.0, {1.0f}, options);
  ASSERT_TRUE(sc.ok());
  EXPECT_EQ(sc->observed, (std::vector<uint8_t>{0, 0, 0, 1}));
}

TEST(ScanContextTest, ReachCellsCountBeamsPassingThroughTheBin) {
  ScanContextOptions options;
  options.num_rings = 4;
  options.num_sectors = 2;
  options.max_range_m = 4.0;
  // Two beams in sector 0: one ends in ring 2, one has no return.
  absl::StatusOr<ScanContext> sc = MakeScanContext(0.1, 0.1, {2.5f, 0.f}, options);
  ASSERT_TRUE(sc.ok());
  EXPECT_EQ(std::vector<float>(sc->cells.begin(), sc->cells.begin() + 4),
            (std::vector<float>{0.5f, 0.5f, 0.5f, 0.f}));
  EXPECT_FLOAT_EQ(sc->ring_key[0], 0.5f);
}

TEST(ScanContextTest, InvalidOptionsAndAnglesAreRejected) {
  EXPECT_FALSE(MakeScanContext(0, 0.01, {1.f}, {.num_rings = 0}).ok());
  EXPECT_FALSE(MakeScanContext(0, 0.0, {1.f}, {}).ok());
  EXPECT_FALSE(MakeScanContext(0, 0.01, {NAN}, {}).ok());
}

TEST(ScanContextTest, IdenticalScansHaveZeroDistanceAtZeroYaw) {
  const ScanContext a = Make(RayCast(IrregularRoom(), {0, 0, 0.3}));
  const ScanContextMatch m = MatchScanContexts(a, a, 0.5);
  EXPECT_NEAR(m.distance, 0.0, 1e-6);
  EXPECT_EQ(m.shift, 0);
  EXPECT_EQ(m.yaw_candidate_query_rad, 0.0);
}

// Pins the sign: the query robot has turned +30 degrees (counter-clockwise)
// relative to the candidate at the same spot, so T_candidate_query.theta is
// +30 degrees = +5 sectors.
TEST(ScanContextTest, YawOfTheBestShiftIsTheQueryHeadingInTheCandidateFrame) {
  const double turn = 5 * 2 * kPi / 60;
  const ScanContext candidate = Make(RayCast(IrregularRoom(), {0.5, 0.5, 0.2}));
  const ScanContext query = Make(RayCast(IrregularRoom(), {0.5, 0.5, 0.2 + turn}));
  const ScanContextMatch m = MatchScanContexts(query, candidate, 0.5);
  EXPECT_NEAR(m.yaw_candidate_query_rad, turn, 1e-9);
  EXPECT_EQ(m.shift, 5);
  EXPECT_LT(m.distance, 0.05);
  const ScanContextMatch back = MatchScanContexts(candidate, query, 0.5);
  EXPECT_NEAR(back.yaw_candidate_query_rad, -turn, 1e-9);
}

TEST(ScanContextTest, SectorKeyAlignmentFindsTheRotation) {
  const double turn = -8 * 2 * kPi / 60;
  const ScanContext candidate = Make(RayCast(IrregularRoom(), {1, 0, 0}));
  const ScanContext query = Make(RayCast(IrregularRoom(), {1, 0, turn}));
  EXPECT_EQ(AlignSectorKeys(query, candidate, 0.5), 60 - 8);
  const ScanContextMatch windowed = MatchScanContexts(query, candidate, 0.5, 3);
  EXPECT_EQ(windowed.shift, 60 - 8);
}

TEST(ScanContextTest, NearbyPlaceIsCloserThanADistantOne) {
  const ScanContext here = Make(RayCast(IrregularRoom(), {0, 0, 0}));
  const ScanContext near = Make(RayCast(IrregularRoom(), {0.4, 0.3, 0.1}));
  const ScanContext far = Make(RayCast(IrregularRoom(), {4, 4, -2.0}));
  EXPECT_LT(MatchScanContexts(here, near, 0.5).distance,
            MatchScanContexts(here, far, 0.5).distance);
}

TEST(ScanContextTest, ShiftsWithTooLittleCommonCoverageAreInadmissible) {
  // A half-circle scan against itself turned by 180 degrees: no common
  // observed sector, so no admissible shift near pi.
  const ScanContext a = Make(RayCast(IrregularRoom(), {0, 0, 0}));
  EXPECT_EQ(ScanContextShiftDistance(a, a, 30, 0.5), 2.0);
  EXPECT_LT(ScanContextShiftDistance(a, a, 10, 0.5), 2.0);  // 2/3 overlap.
  EXPECT_EQ(ScanContextShiftDistance(a, a, 20, 0.5), 2.0);  // 1/3 overlap.
}

}  // namespace
}  // namespace loopmap
