#include "client/image_eval/pr_metrics.h"

#include "gtest/gtest.h"

namespace loopmap {
namespace {

TEST(PrMetricsTest, PerfectDetectorHasUnitApAndFullRecallAtFullPrecision) {
  const std::vector<QueryDecision> d = {{1, 0, true, true, true, 9.0},
                                        {2, 0, true, true, true, 8.0},
                                        {3, 0, false, true, false, 1.0}};
  const PrSummary s = ComputePrSummary(d);
  EXPECT_EQ(s.positives, 2);
  EXPECT_DOUBLE_EQ(s.average_precision, 1.0);
  EXPECT_DOUBLE_EQ(s.recall_at_full_precision, 1.0);
  EXPECT_DOUBLE_EQ(s.threshold_at_full_precision, 8.0);
  ASSERT_EQ(s.curve.size(), 3u);
  EXPECT_NEAR(s.curve.back().precision, 2.0 / 3.0, 1e-12);
}

TEST(PrMetricsTest, WrongCandidateOfALoopQueryIsAFalsePositive) {
  const std::vector<QueryDecision> d = {{1, 0, true, true, false, 9.0},
                                        {2, 0, true, true, true, 8.0},
                                        {3, 0, true, false, false, 0.0}};
  const PrSummary s = ComputePrSummary(d);
  EXPECT_EQ(s.positives, 3);
  EXPECT_DOUBLE_EQ(s.recall_at_full_precision, 0.0);
  // Points: (P 0, R 0), (P 1/2, R 1/3).
  EXPECT_NEAR(s.average_precision, 0.5 / 3.0, 1e-12);
}

TEST(PrMetricsTest, TiedScoresAreAcceptedTogether) {
  const std::vector<QueryDecision> d = {{1, 0, true, true, true, 5.0},
                                        {2, 0, false, true, false, 5.0}};
  const PrSummary s = ComputePrSummary(d);
  ASSERT_EQ(s.curve.size(), 1u);
  EXPECT_DOUBLE_EQ(s.curve[0].precision, 0.5);
  EXPECT_DOUBLE_EQ(s.recall_at_full_precision, 0.0);
}

TEST(PrMetricsTest, RecallAtKCountsOnlyQueriesWithLoops) {
  const std::vector<std::vector<bool>> ranked = {{false, true}, {true}, {false, false}, {true}};
  const std::vector<bool> has_loop = {true, true, true, false};
  EXPECT_NEAR(RecallAtK(ranked, has_loop, 1), 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(RecallAtK(ranked, has_loop, 5), 2.0 / 3.0, 1e-12);
}

}  // namespace
}  // namespace loopmap
