#include "core/appearance/haar_index.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <random>
#include <set>
#include <vector>

#include "gtest/gtest.h"

namespace loopmap {
namespace {

using ScoredNode = HaarIndex::ScoredNode;

// Random but image-like signatures: coefficients concentrate at low
// frequencies (as in natural images) so inverted lists overlap heavily, and the
// averages take few distinct values so that exact score ties are common.
HaarSignature RandomSignature(std::mt19937_64& rng, int m) {
  HaarSignature s;
  std::uniform_int_distribution<int> level(0, 4);
  for (int c = 0; c < 3; ++c) s.average[c] = (level(rng) - (c == 0 ? 0 : 2)) / 5.0;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int c = 0; c < 3; ++c) {
    std::set<int32_t> used;
    std::vector<int32_t>& coefs = s.coefficients[c];
    while (static_cast<int>(coefs.size()) < m) {
      const int i = static_cast<int>(128 * std::pow(u(rng), 3));
      const int j = static_cast<int>(128 * std::pow(u(rng), 3));
      const int32_t k = i * 128 + j;
      if (k == 0 || !used.insert(k).second) continue;
      coefs.push_back(u(rng) < 0.5 ? k : -k);
    }
    std::sort(coefs.begin(), coefs.end());
  }
  return s;
}

struct Corpus {
  std::vector<NodeId> ids;
  std::vector<HaarSignature> signatures;
};

// `n` nodes with sparse, shuffled ids; every fifth node duplicates an earlier
// signature so that ties between different ids occur.
Corpus RandomCorpus(std::mt19937_64& rng, int n, int m) {
  Corpus corpus;
  std::vector<int64_t> raw(n);
  for (int i = 0; i < n; ++i) raw[i] = 3 * i + 1;
  std::shuffle(raw.begin(), raw.end(), rng);
  for (int i = 0; i < n; ++i) {
    corpus.ids.push_back(NodeId(raw[i]));
    if (i > 0 && i % 5 == 0) {
      corpus.signatures.push_back(corpus.signatures[rng() % i]);
    } else {
      corpus.signatures.push_back(RandomSignature(rng, m));
    }
  }
  return corpus;
}

// Independent reference: score everything with HaarScore, sort, cut.
std::vector<ScoredNode> Reference(const Corpus& corpus, const HaarSignature& query, size_t k,
                                  const std::function<bool(NodeId)>& keep, HaarWeightSet set) {
  std::vector<ScoredNode> all;
  for (size_t i = 0; i < corpus.ids.size(); ++i) {
    if (keep(corpus.ids[i])) {
      all.push_back({corpus.ids[i], HaarScore(query, corpus.signatures[i], set)});
    }
  }
  std::sort(all.begin(), all.end(), [](const ScoredNode& a, const ScoredNode& b) {
    return a.score != b.score ? a.score < b.score : a.id < b.id;
  });
  if (all.size() > k) all.resize(k);
  return all;
}

HaarIndex BuildIndex(const Corpus& corpus, HaarWeightSet set) {
  HaarIndex index(set);
  for (size_t i = 0; i < corpus.ids.size(); ++i) index.Add(corpus.ids[i], corpus.signatures[i]);
  return index;
}

void ExpectQueriesMatchReference(const Corpus& corpus, const HaarIndex& index, std::mt19937_64& rng,
                                 int m, int trials = 12) {
  const std::vector<std::function<bool(NodeId)>> filters = {
      [](NodeId) { return true; },
      [](NodeId id) { return id.value() % 2 == 0; },
      [](NodeId id) { return id.value() % 7 != 3; },
      [](NodeId) { return false; },
  };
  const size_t n = corpus.ids.size();
  for (int trial = 0; trial < trials; ++trial) {
    // Half the queries are stored signatures (self and duplicate ties), half new.
    const HaarSignature query =
        trial % 2 == 0 ? corpus.signatures[rng() % n] : RandomSignature(rng, m);
    for (const size_t k : {size_t{0}, size_t{1}, size_t{5}, size_t{37}, n, n + 10}) {
      for (size_t f = 0; f < filters.size(); ++f) {
        const std::vector<ScoredNode> expected =
            Reference(corpus, query, k, filters[f], index.weight_set());
        const std::vector<ScoredNode> fast = index.Query(query, k, filters[f]);
        const std::vector<ScoredNode> brute = index.BruteForceQuery(query, k, filters[f]);
        ASSERT_EQ(fast, expected) << "trial " << trial << " k " << k << " filter " << f;
        ASSERT_EQ(brute, expected) << "trial " << trial << " k " << k << " filter " << f;
      }
    }
  }
}

TEST(HaarIndexTest, QueryReturnsExactlyTheBruteForceResult) {
  std::mt19937_64 rng(7);
  const Corpus corpus = RandomCorpus(rng, 600, 60);
  const HaarIndex index = BuildIndex(corpus, HaarWeightSet::kScanned);
  ASSERT_EQ(index.size(), 600u);
  ExpectQueriesMatchReference(corpus, index, rng, 60);
}

TEST(HaarIndexTest, QueryMatchesBruteForceWithPaintedWeightsAndSmallM) {
  std::mt19937_64 rng(8);
  const Corpus corpus = RandomCorpus(rng, 300, 10);
  const HaarIndex index = BuildIndex(corpus, HaarWeightSet::kPainted);
  ExpectQueriesMatchReference(corpus, index, rng, 10);
}

TEST(HaarIndexTest, QueryMatchesBruteForceWhenWeightsOverflowSixteenBits) {
  // 3 x 1000 coefficients sum to more than 65535 hundredths: the wide
  // accumulator path.
  std::mt19937_64 rng(9);
  const Corpus corpus = RandomCorpus(rng, 60, 1000);
  const HaarIndex index = BuildIndex(corpus, HaarWeightSet::kScanned);
  ASSERT_GT(-HaarBestPossibleScore(corpus.signatures[1], HaarWeightSet::kScanned), 655.35);
  ExpectQueriesMatchReference(corpus, index, rng, 1000);
}

TEST(HaarIndexTest, QueryMatchesBruteForceWhenPopularListsBecomeBitmaps) {
  // Image-like skew makes the coarse lists dense once the index reaches 4096
  // nodes. Then the distribution changes (a different environment: uniformly
  // spread coefficients), so by 16384 nodes the old dense lists have thinned
  // out and fall back to sparse.
  std::mt19937_64 rng(16);
  Corpus corpus = RandomCorpus(rng, 4096, 60);
  HaarIndex index = BuildIndex(corpus, HaarWeightSet::kScanned);
  const size_t dense_at_4096 = index.DenseListCount();
  EXPECT_GT(dense_at_4096, 10u);
  ExpectQueriesMatchReference(corpus, index, rng, 60, 3);
  std::uniform_int_distribution<int32_t> any_index(1, 16383);
  for (int i = 0; i < 16384 - 4096; ++i) {
    HaarSignature s;
    for (auto& coefs : s.coefficients) {
      std::set<int32_t> used;
      while (coefs.size() < 60) {
        const int32_t k = any_index(rng);
        if (used.insert(k).second) coefs.push_back(rng() % 2 ? k : -k);
      }
      std::sort(coefs.begin(), coefs.end());
    }
    corpus.ids.push_back(NodeId(1000000 + i));
    corpus.signatures.push_back(s);
    index.Add(corpus.ids.back(), s);
  }
  EXPECT_LT(index.DenseListCount(), dense_at_4096);
  ExpectQueriesMatchReference(corpus, index, rng, 60, 3);
}

TEST(HaarIndexTest, TruncateAnswersAsIfTheRemovedNodesHadNeverBeenAdded) {
  // 5000 nodes: past 4096 the coarse lists are bitmaps, so both
  // representations lose their tails.
  std::mt19937_64 rng(23);
  Corpus corpus = RandomCorpus(rng, 5000, 60);
  HaarIndex index = BuildIndex(corpus, HaarWeightSet::kScanned);
  ASSERT_GT(index.DenseListCount(), 0u);
  index.Truncate(4321);
  const std::vector<NodeId> removed(corpus.ids.begin() + 4321, corpus.ids.end());
  corpus.ids.resize(4321);
  corpus.signatures.resize(4321);
  EXPECT_EQ(index.size(), 4321u);
  ExpectQueriesMatchReference(corpus, index, rng, 60, 4);
  // The removed ids may be added again, with other signatures (a replay).
  Corpus more = RandomCorpus(rng, 700, 60);
  for (size_t i = 0; i < more.ids.size(); ++i) {
    const NodeId id = i < 300 ? removed[i] : NodeId(1000000 + static_cast<int64_t>(i));
    corpus.ids.push_back(id);
    corpus.signatures.push_back(more.signatures[i]);
    index.Add(id, more.signatures[i]);
  }
  ExpectQueriesMatchReference(corpus, index, rng, 60, 4);
  index.Truncate(0);
  EXPECT_EQ(index.size(), 0u);
  EXPECT_TRUE(index.Query(corpus.signatures[0], 5, [](NodeId) { return true; }).empty());
}

TEST(HaarIndexTest, ASelfQueryFindsTheNodeWithTheBestPossibleScore) {
  std::mt19937_64 rng(10);
  HaarIndex index;
  std::vector<HaarSignature> signatures;
  for (int i = 0; i < 200; ++i) {
    signatures.push_back(RandomSignature(rng, 60));
    index.Add(NodeId(i), signatures.back());
  }
  const auto all = [](NodeId) { return true; };
  const std::vector<ScoredNode> top = index.Query(signatures[42], 3, all);
  ASSERT_EQ(top.size(), 3u);
  EXPECT_EQ(top[0].id, NodeId(42));
  EXPECT_EQ(top[0].score, HaarBestPossibleScore(signatures[42], HaarWeightSet::kScanned));
  EXPECT_LE(top[0].score, top[1].score);
  EXPECT_LE(top[1].score, top[2].score);
}

TEST(HaarIndexTest, TiesAreBrokenBySmallerIdWhateverTheInsertionOrder) {
  std::mt19937_64 rng(11);
  const HaarSignature s = RandomSignature(rng, 60);
  HaarIndex index;
  for (const int64_t id : {70, 3, 51, 12}) index.Add(NodeId(id), s);
  const std::vector<ScoredNode> top = index.Query(s, 3, [](NodeId) { return true; });
  ASSERT_EQ(top.size(), 3u);
  EXPECT_EQ(top[0].id, NodeId(3));
  EXPECT_EQ(top[1].id, NodeId(12));
  EXPECT_EQ(top[2].id, NodeId(51));
}

TEST(HaarIndexTest, FilteredNodesAreNeverReturnedAndKeepIsAskedOnlyAboutCandidates) {
  std::mt19937_64 rng(12);
  HaarIndex index;
  std::vector<HaarSignature> signatures;
  for (int i = 0; i < 1000; ++i) {
    signatures.push_back(RandomSignature(rng, 60));
    index.Add(NodeId(i), signatures.back());
  }
  std::set<int64_t> asked;
  const std::vector<ScoredNode> top = index.Query(signatures[5], 4, [&](NodeId id) {
    EXPECT_TRUE(asked.insert(id.value()).second) << "asked twice about " << id;
    return id != NodeId(5);
  });
  ASSERT_EQ(top.size(), 4u);
  for (const ScoredNode& node : top) EXPECT_NE(node.id, NodeId(5));
  EXPECT_TRUE(asked.count(5));
  EXPECT_LT(asked.size(), 1000u);  // Lazy: far from every node.
}

TEST(HaarIndexTest, EmptyIndexAndZeroKReturnNothing) {
  std::mt19937_64 rng(13);
  const HaarSignature s = RandomSignature(rng, 60);
  HaarIndex index;
  EXPECT_TRUE(index.Query(s, 5, [](NodeId) { return true; }).empty());
  EXPECT_TRUE(index.BruteForceQuery(s, 5, [](NodeId) { return true; }).empty());
  index.Add(NodeId(0), s);
  EXPECT_TRUE(index.Query(s, 0, [](NodeId) { return true; }).empty());
  EXPECT_EQ(index.Query(s, 5, [](NodeId) { return true; }).size(), 1u);
}

TEST(HaarIndexTest, ReportsMemoryGrowingWithNodes) {
  std::mt19937_64 rng(14);
  HaarIndex index;
  const size_t empty = index.MemoryBytes();
  for (int i = 0; i < 1000; ++i) index.Add(NodeId(i), RandomSignature(rng, 60));
  // At least the 180 uint32 postings and 180 int16 coefficients of each node.
  EXPECT_GE(index.MemoryBytes() - empty, 1000u * 180 * 6);
}

TEST(HaarIndexDeathTest, AddingAnIdTwiceIsAProgrammerError) {
  std::mt19937_64 rng(15);
  const HaarSignature s = RandomSignature(rng, 60);
  HaarIndex index;
  index.Add(NodeId(1), s);
  EXPECT_DEATH(index.Add(NodeId(1), s), "already added");
  EXPECT_DEATH(index.Add(NodeId(), s), "invalid NodeId");
  HaarSignature bad = s;
  bad.coefficients[0].push_back(20000);
  EXPECT_DEATH(index.Add(NodeId(2), bad), "invalid signature");
}

}  // namespace
}  // namespace loopmap
