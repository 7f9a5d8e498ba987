// Test-only: optimise a standard benchmark graph from LOOPMAP_DATA on both
// backends and expect the known optimum chi2 (g2o's convention,
// ALGORITHMS.md §7) from each, and the default (Se2GaussNewton) to take
// Ceres' iterations to the same poses.
#ifndef LOOPMAP_CLIENT_GRAPH_IO_TESTING_EXPECT_OPTIMUM_H_
#define LOOPMAP_CLIENT_GRAPH_IO_TESTING_EXPECT_OPTIMUM_H_

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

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
  std::vector<Se2OptimizerResult> results;
  for (Se2OptimizerOptions::Backend backend :
       {Se2OptimizerOptions::Backend::kGaussNewton, Se2OptimizerOptions::Backend::kCeres}) {
    Se2OptimizerOptions options;
    options.initialization = init;
    options.backend = backend;
    absl::StatusOr<Se2OptimizerResult> result = OptimizeSe2(graph->problem, options);
    ASSERT_TRUE(result.ok()) << result.status();
    EXPECT_NEAR(result->summary.final_chi2, optimum_chi2, 1e-6 * optimum_chi2)
        << relative << " init " << Se2InitializationName(init) << ": " << result->summary.iterations
        << " iterations, " << result->summary.message;
    results.push_back(*std::move(result));
  }
  EXPECT_EQ(results[0].summary.message, "Se2GaussNewton");
  EXPECT_EQ(results[0].summary.iterations, results[1].summary.iterations) << relative;
  double max_m = 0, max_rad = 0;
  for (size_t k = 0; k < results[0].poses.size(); ++k) {
    const Pose2& a = results[0].poses[k];
    const Pose2& b = results[1].poses[k];
    max_m = std::max(max_m, std::hypot(a.x - b.x, a.y - b.y));
    max_rad = std::max(max_rad, std::abs(WrapAngle(a.theta - b.theta)));
  }
  EXPECT_LE(max_m, 1e-9) << relative << ": largest position difference between the backends";
  EXPECT_LE(max_rad, 1e-9) << relative << ": largest heading difference between the backends";
}

}  // namespace loopmap::testing

#endif  // LOOPMAP_CLIENT_GRAPH_IO_TESTING_EXPECT_OPTIMUM_H_
