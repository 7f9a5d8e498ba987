# Pose-graph optimisation on Ceres in g2o's EDGE_SE2 convention: the problem
# type, initial guesses, the analytic cost and the optimiser. Ceres is linked
# PRIVATE; se2_edge_cost.h (tests, benchmarks) needs Ceres::ceres itself.
add_library(loopmap_optimizer
  edge_information.cc
  false_loop_injector.cc
  loop_consistency_gate.cc
  se2_initialization.cc
  se2_optimizer.cc
  se2_problem.cc
  se3_optimizer.cc
  se3_problem.cc)
add_library(loopmap::optimizer ALIAS loopmap_optimizer)
target_link_libraries(loopmap_optimizer
  PUBLIC loopmap::graph Eigen3::Eigen absl::status absl::statusor
  PRIVATE Ceres::ceres absl::str_format)

loopmap_test(se2_problem_test SOURCES se2_problem_test.cc
  LIBS loopmap::optimizer LABELS unit)
loopmap_test(edge_information_test SOURCES edge_information_test.cc
  LIBS loopmap::optimizer LABELS unit)
loopmap_test(se2_edge_cost_test SOURCES se2_edge_cost_test.cc
  LIBS loopmap::optimizer Ceres::ceres LABELS unit)
loopmap_test(se2_initialization_test SOURCES se2_initialization_test.cc
  LIBS loopmap::optimizer LABELS unit)
loopmap_test(se2_optimizer_test SOURCES se2_optimizer_test.cc
  LIBS loopmap::optimizer LABELS unit)
loopmap_test(false_loop_injector_test SOURCES false_loop_injector_test.cc
  LIBS loopmap::optimizer LABELS unit)

# Robust back end: kernels on loop edges (Huber, Cauchy, DCS, GNC-TLS) and the
# outlier-rejection pipeline with per-loop verdicts. Real-data evals (M3500 in
# client/graph_io, Bicocca and TUC corridor here) are LABELS eval.
target_sources(loopmap_optimizer PRIVATE outlier_rejection.cc robust_se2_solver.cc)
# Warm Gauss-Newton solves that keep the symbolic factorisation
# (se2_gauss_newton.h), for stage 4 of outlier rejection and the walk.
target_sources(loopmap_optimizer PRIVATE se2_gauss_newton.cc)
loopmap_test(se2_gauss_newton_test SOURCES se2_gauss_newton_test.cc
  LIBS loopmap::optimizer LABELS unit)
loopmap_test(indexed_frontier_test SOURCES indexed_frontier_test.cc
  LIBS loopmap::optimizer LABELS unit)
loopmap_test(robust_se2_solver_test SOURCES robust_se2_solver_test.cc
  LIBS loopmap::optimizer LABELS unit)
loopmap_test(outlier_rejection_test SOURCES outlier_rejection_test.cc
  LIBS loopmap::optimizer LABELS unit)
loopmap_test(robust_bicocca_eval_test SOURCES robust_bicocca_eval_test.cc
  LIBS loopmap::graph_io loopmap::optimizer LABELS eval)

# Time-ordered loop acceptance against the warm-started estimate
# (incremental_loop_gate.h), selectable in OutlierRejectionOptions.
target_sources(loopmap_optimizer PRIVATE incremental_loop_gate.cc path_covariance_search.cc
  path_chi2_tester.cc)
loopmap_test(incremental_loop_gate_test SOURCES incremental_loop_gate_test.cc
  LIBS loopmap::optimizer LABELS unit)
# The walk's windowed re-solves on M3500 against full ones (LABELS eval).
loopmap_test(windowed_walk_m3500_eval_test SOURCES windowed_walk_m3500_eval_test.cc
  LIBS loopmap::graph_io loopmap::optimizer LABELS eval)

# iSAM2-style incremental smoothing without Ceres (incremental_smoother.h):
# a Bayes tree of singleton cliques over dense 3x3 blocks, re-eliminated only
# where an update touches it.
target_sources(loopmap_optimizer PRIVATE elimination_ordering.cc incremental_smoother.cc
  se2_bayes_tree.cc)
loopmap_test(incremental_smoother_test SOURCES incremental_smoother_test.cc
  LIBS loopmap::optimizer LABELS unit)
loopmap_test(elimination_ordering_test SOURCES elimination_ordering_test.cc
  LIBS loopmap::optimizer LABELS unit)
loopmap_test(se2_bayes_tree_test SOURCES se2_bayes_tree_test.cc
  LIBS loopmap::optimizer LABELS unit)
