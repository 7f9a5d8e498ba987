// The optimiser reaches the known optimum (g2o's chi2, ALGORITHMS.md §7) on
// the larger standard graphs in LOOPMAP_DATA, including the two traps: LM from
// city10000's file guess, and manhattan from chained odometry. Fails when
// the data is absent. Label eval.
#include "client/graph_io/testing/expect_optimum.h"
#include "gtest/gtest.h"

namespace loopmap {
namespace {

using ::loopmap::testing::ExpectOptimum;

TEST(StandardGraphsEvalTest, City10000ReachesItsOptimumFromTheSpanningTree) {
  ExpectOptimum("pose-graphs/se-sync/city10000.g2o", 511.985164, Se2Initialization::kSpanningTree);
}

TEST(StandardGraphsEvalTest, City10000ReachesItsOptimumFromTheFileGuess) {
  ExpectOptimum("pose-graphs/se-sync/city10000.g2o", 511.985164, Se2Initialization::kFromProblem);
}

TEST(StandardGraphsEvalTest, ManhattanReachesItsOptimumFromTheSpanningTree) {
  ExpectOptimum("pose-graphs/se-sync/manhattan.g2o", 3549.036796, Se2Initialization::kSpanningTree);
}

}  // namespace
}  // namespace loopmap
