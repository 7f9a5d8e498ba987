// The optimiser reaches the known optimum (g2o's chi2, ALGORITHMS.md §7) on
// the small standard benchmark graphs in LOOPMAP_DATA; skipped when absent.
#include <cstdlib>
#include <filesystem>
#include <string>

#include "client/graph_io/se2_graph_io.h"
#include "core/graph/optimizer/se2_optimizer.h"
#include "gtest/gtest.h"

namespace loopmap {
namespace {

std::string DataPath(const std::string& relative) {
  const char* root = std::getenv("LOOPMAP_DATA");
  return std::string(root != nullptr ? root : "../shared/data") + "/" + relative;
}

void ExpectOptimum(const std::string& relative, double optimum_chi2, Se2Initialization init) {
  const std::string path = DataPath(relative);
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " not present (set LOOPMAP_DATA)";
  absl::StatusOr<Se2GraphFile> graph = ReadSe2GraphFile(path);
  ASSERT_TRUE(graph.ok()) << graph.status();
  Se2OptimizerOptions options;
  options.initialization = init;
  absl::StatusOr<Se2OptimizerResult> result = OptimizeSe2(graph->problem, options);
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_NEAR(result->summary.final_chi2, optimum_chi2, 1e-6 * optimum_chi2)
      << relative << " init " << Se2InitializationName(init) << ": " << result->summary.iterations
      << " iterations, " << result->summary.message;
}

TEST(StandardGraphsTest, IntelReachesItsOptimumFromTheSpanningTree) {
  ExpectOptimum("pose-graphs/se-sync/intel.g2o", 45.004696, Se2Initialization::kSpanningTree);
}

TEST(StandardGraphsTest, IntelReachesItsOptimumFromTheFileVertices) {
  ExpectOptimum("pose-graphs/se-sync/intel.g2o", 45.004696, Se2Initialization::kFromProblem);
}

TEST(StandardGraphsTest, M3500ReachesItsOptimumFromTheSpanningTree) {
  ExpectOptimum("pose-graphs/carlone/input_M3500_g2o.g2o", 137.912951,
                Se2Initialization::kSpanningTree);
}

}  // namespace
}  // namespace loopmap
