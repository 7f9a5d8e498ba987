// The optimiser reaches the known optimum (g2o's chi2, ALGORITHMS.md §7) on
// the small standard benchmark graphs in LOOPMAP_DATA; fails when they are
// absent (the cases are RealData, so `make eval` runs them).
#include "client/graph_io/testing/expect_optimum.h"
#include "gtest/gtest.h"

namespace loopmap {
namespace {

using ::loopmap::testing::ExpectOptimum;

TEST(StandardGraphsRealDataTest, IntelReachesItsOptimumFromTheSpanningTree) {
  ExpectOptimum("pose-graphs/se-sync/intel.g2o", 45.004696, Se2Initialization::kSpanningTree);
}

TEST(StandardGraphsRealDataTest, IntelReachesItsOptimumFromTheFileVertices) {
  ExpectOptimum("pose-graphs/se-sync/intel.g2o", 45.004696, Se2Initialization::kFromProblem);
}

TEST(StandardGraphsRealDataTest, M3500ReachesItsOptimumFromTheSpanningTree) {
  ExpectOptimum("pose-graphs/carlone/input_M3500_g2o.g2o", 137.912951,
                Se2Initialization::kSpanningTree);
}

}  // namespace
}  // namespace loopmap
