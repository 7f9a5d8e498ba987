#include "core/appearance/bow/bow_index.h"

#include <random>

#include "gtest/gtest.h"

namespace loopmap {
namespace {

// A bag of `n` draws from a Zipf-like word distribution over `vocabulary`.
BowBag RandomBag(std::mt19937& rng, int n, int vocabulary) {
  std::vector<BowWordId> words;
  for (int i = 0; i < n; ++i) {
    const double u = std::uniform_real_distribution<double>(0.0, 1.0)(rng);
    words.push_back(static_cast<BowWordId>(std::pow(u, 3.0) * vocabulary));
  }
  return MakeBowBag(words);
}

TEST(BowIndexTest, RejectsGrowthNotAboveOne) {
  EXPECT_FALSE(BowIndexOptions{.refresh_growth = 1.0}.Validate().ok());
  EXPECT_TRUE(BowIndexOptions{}.Validate().ok());
}

TEST(BowIndexTest, EveryNodeMatchesItselfBestWithScoreOne) {
  for (BowScoring scoring : {BowScoring::kL1, BowScoring::kL2}) {
    std::mt19937 rng(1);
    BowIndex index(BowIndexOptions{.scoring = scoring});
    std::vector<BowBag> bags;
    for (int i = 0; i < 50; ++i) {
      bags.push_back(RandomBag(rng, 200, 3000));
      index.Add(NodeId(i), bags.back());
    }
    for (int i = 0; i < 50; ++i) {
      const auto top = index.Query(bags[i], 2, [](NodeId) { return true; });
      ASSERT_EQ(top.size(), 2u);
      EXPECT_EQ(top[0].id, NodeId(i));
      EXPECT_NEAR(top[0].score, 1.0, 1e-5);
      EXPECT_LT(top[1].score, top[0].score);
    }
  }
}

TEST(BowIndexTest, InvertedIndexEqualsBruteForceAcrossIdfRefreshes) {
  for (BowScoring scoring : {BowScoring::kL1, BowScoring::kL2}) {
    std::mt19937 rng(2);
    // Small refresh threshold so both refreshed and not-yet-refreshed
    // weights are exercised.
    BowIndex index(
        BowIndexOptions{.scoring = scoring, .refresh_every_add_below = 20, .refresh_growth = 1.5});
    for (int i = 0; i < 300; ++i) {
      index.Add(NodeId(1000 - i), RandomBag(rng, 100, 5000));
      if (i % 7 != 0) continue;
      const BowBag query = RandomBag(rng, 100, 5000);
      const auto keep = [](NodeId id) { return id.value() % 3 != 0; };
      for (size_t k : {size_t{1}, size_t{5}, size_t{1000}}) {
        const auto fast = index.Query(query, k, keep);
        EXPECT_EQ(fast, index.BruteForceQuery(query, k, keep)) << "node " << i << " k " << k;
        for (const auto& s : fast) EXPECT_NE(s.id.value() % 3, 0);
      }
    }
    EXPECT_GT(index.refresh_count(), 20u);
    EXPECT_LT(index.refresh_count(), 40u);
  }
}

TEST(BowIndexTest, RareSharedWordsOutweighCommonOnes) {
  BowIndex index;
  // Word 0 is in every node (idf ~0); word 1 only in node 1, word 2 only in
  // node 2.
  index.Add(NodeId(1), BowBag{{{0, 5}, {1, 1}}});
  index.Add(NodeId(2), BowBag{{{0, 1}, {2, 1}}});
  index.Add(NodeId(3), BowBag{{{0, 1}, {3, 1}}});
  const auto top = index.Query(BowBag{{{0, 1}, {2, 1}}}, 3, [](NodeId) { return true; });
  ASSERT_EQ(top.size(), 3u);
  EXPECT_EQ(top[0].id, NodeId(2));
}

TEST(BowIndexTest, NodesWithoutSharedWordsAreNotReturned) {
  BowIndex index;
  index.Add(NodeId(1), BowBag{{{1, 1}}});
  index.Add(NodeId(2), BowBag{});
  EXPECT_TRUE(index.Query(BowBag{{{2, 1}}}, 5, [](NodeId) { return true; }).empty());
  EXPECT_TRUE(index.BruteForceQuery(BowBag{{{2, 1}}}, 5, [](NodeId) { return true; }).empty());
}

}  // namespace
}  // namespace loopmap
