// Test-only: optimise a standard benchmark graph from LOOPMAP_DATA and
// expect the known optimum chi2 (g2o's convention, ALGORITHMS.md §7).
#ifndef LOOPMAP_CLIENT_GRAPH_IO_TESTING_EXPECT_OPTIMUM_H_
#define LOOPMAP_CLIENT_GRAPH_IO_TESTING_EXPECT_OPTIMUM_H_

#include <filesystem>
#include <string>

#include "client/graph_io/se2_graph_io.h"
#include "core/graph/optimizer/se2_optimizer.h"
#include "gtest/gtest.h"
#include "tests/testing/real_data.h"

namespace loopmap::testing {

inline void ExpectOptimum(const std::string& relative, double optimum_chi2,
                          Se2Initialization init) {
  const absl::StatusOr<std::filesystem::path> path = RealDataPath(relative);
  ASSERT_TRUE(path.ok()) << path.status();
  absl::StatusOr<Se2GraphFile> graph = ReadSe2GraphFile(path->string());
  ASSERT_TRUE(graph.ok()) << graph.status();
  Se2OptimizerOptions options;
  options.initialization = init;
  absl::StatusOr<Se2OptimizerResult> result = OptimizeSe2(graph->problem, options);
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_NEAR(result->summary.final_chi2, optimum_chi2, 1e-6 * optimum_chi2)
      << relative << " init " << Se2InitializationName(init) << ": " << result->summary.iterations
      << " iterations, " << result->summary.message;
}

}  // namespace loopmap::testing

#endif  // LOOPMAP_CLIENT_GRAPH_IO_TESTING_EXPECT_OPTIMUM_H_
