# Pose graph values and the pure algorithms over them (variance model,
# Duckett relaxation). Depends only on base/ and core/types.h.
add_library(loopmap_graph
  node_diff.cc
  path_variance.cc
  pose_graph_validation.cc
  relaxation.cc
  variance_model.cc)
add_library(loopmap::graph ALIAS loopmap_graph)
target_link_libraries(loopmap_graph PUBLIC loopmap::base absl::status absl::strings
                      absl::flat_hash_map)

loopmap_test(variance_model_test SOURCES variance_model_test.cc LIBS loopmap::graph LABELS unit)
loopmap_test(relaxation_test SOURCES relaxation_test.cc LIBS loopmap::graph LABELS unit)
loopmap_test(node_diff_test SOURCES node_diff_test.cc LIBS loopmap::graph LABELS unit)
loopmap_test(path_variance_test SOURCES path_variance_test.cc LIBS loopmap::graph LABELS unit)
add_subdirectory(optimizer)
