#include "core/appearance/laser/scan_context_index.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "core/appearance/laser/testing/synthetic_scans.h"
#include "gtest/gtest.h"

namespace loopmap {
namespace {

using Match = ScanContextIndex::Match;

// Descriptors of scans from random poses in the room; every seventh repeats
// an earlier one so exact ties between different ids occur.
std::vector<ScanContext> RandomDescriptors(int n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(-3.5, 7.5), uy(-2.5, 1.5), ut(-3.1, 3.1);
  std::vector<ScanContext> out;
  for (int i = 0; i < n; ++i) {
    if (i > 0 && i % 7 == 0) {
      out.push_back(out[rng() % i]);
      continue;
    }
    const testing::SyntheticScan s =
        testing::RayCast(testing::IrregularRoom(), {ux(rng), uy(rng), ut(rng)});
    out.push_back(*MakeScanContext(s.angle_min, s.angle_increment, s.ranges, {}));
  }
  return out;
}

std::vector<Match> LinearRingKeyNeighbours(const std::vector<ScanContext>& all,
                                           const std::vector<NodeId>& ids, const ScanContext& q,
                                           size_t n, auto keep) {
  std::vector<std::pair<float, int64_t>> d;
  for (size_t i = 0; i < all.size(); ++i) {
    if (!keep(ids[i])) continue;
    float s = 0.f;
    for (size_t r = 0; r < q.ring_key.size(); ++r) {
      const float x = q.ring_key[r] - all[i].ring_key[r];
      s += x * x;
    }
    d.push_back({s, ids[i].value()});
  }
  std::sort(d.begin(), d.end());
  std::vector<Match> out;
  for (size_t i = 0; i < std::min(n, d.size()); ++i) {
    out.push_back(
        {NodeId(d[i].second), std::sqrt(double{d[i].first}), 0, 0, std::sqrt(double{d[i].first})});
  }
  return out;
}

TEST(ScanContextIndexTest, RingKeyStageIsExactAcrossTreeAndTail) {
  const std::vector<ScanContext> all = RandomDescriptors(1500, 7);
  ScanContextIndex index;
  std::vector<NodeId> ids;
  for (size_t i = 0; i < all.size(); ++i) {
    ids.push_back(NodeId(static_cast<int64_t>(1000 - i * 3 + 5000)));
    index.Add(ids.back(), all[i]);
  }
  const std::vector<ScanContext> queries = RandomDescriptors(30, 99);
  auto keep_odd = [](NodeId id) { return id.value() % 2 == 1; };
  for (const ScanContext& q : queries) {
    EXPECT_EQ(index.RingKeyNeighbours(q, 12, keep_odd),
              LinearRingKeyNeighbours(all, ids, q, 12, keep_odd));
  }
}

TEST(ScanContextIndexTest, QueryEqualsBruteForceWhenAllNodesAreCandidates) {
  const std::vector<ScanContext> all = RandomDescriptors(60, 3);
  ScanContextIndex index({.num_candidates = 100});
  for (size_t i = 0; i < all.size(); ++i) index.Add(NodeId(static_cast<int64_t>(i + 1)), all[i]);
  auto keep_all = [](NodeId) { return true; };
  for (const ScanContext& q : RandomDescriptors(10, 4)) {
    EXPECT_EQ(index.Query(q, 5, keep_all), index.BruteForceQuery(q, 5, keep_all));
  }
}

TEST(ScanContextIndexTest, QueryFindsTheSamePlaceAndSkipsExcludedNodes) {
  const std::vector<ScanContext> all = RandomDescriptors(400, 11);
  ScanContextIndex index;
  for (size_t i = 0; i < all.size(); ++i) index.Add(NodeId(static_cast<int64_t>(i + 1)), all[i]);
  const std::vector<Match> hit = index.Query(all[123], 3, [](NodeId) { return true; });
  ASSERT_FALSE(hit.empty());
  EXPECT_NEAR(hit[0].distance, 0.0, 1e-6);
  const std::vector<Match> excluded =
      index.Query(all[123], 3, [](NodeId id) { return id.value() != 124; });
  for (const Match& m : excluded) EXPECT_NE(m.id.value(), 124);
  EXPECT_TRUE(index.Query(all[0], 3, [](NodeId) { return false; }).empty());
}

TEST(ScanContextIndexTest, ResultsAreSortedByDistanceThenId) {
  const std::vector<ScanContext> all = RandomDescriptors(300, 5);
  ScanContextIndex index;
  for (size_t i = 0; i < all.size(); ++i) index.Add(NodeId(static_cast<int64_t>(i + 1)), all[i]);
  const std::vector<Match> r = index.Query(all[7], 10, [](NodeId) { return true; });
  ASSERT_EQ(r.size(), 10u);
  for (size_t i = 1; i < r.size(); ++i) {
    EXPECT_TRUE(r[i - 1].distance < r[i].distance ||
                (r[i - 1].distance == r[i].distance && r[i - 1].id.value() < r[i].id.value()));
  }
}

TEST(ScanContextIndexTest, InvalidOptionsAreRejected) {
  EXPECT_FALSE((ScanContextIndexOptions{.num_candidates = 0}).Validate().ok());
  EXPECT_FALSE((ScanContextIndexOptions{.search_radius = -1}).Validate().ok());
  EXPECT_TRUE((ScanContextIndexOptions{.search_radius = 0}).Validate().ok());
  EXPECT_TRUE(ScanContextIndexOptions{}.Validate().ok());
}

}  // namespace
}  // namespace loopmap
