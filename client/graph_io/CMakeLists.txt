# Pose-graph file formats: g2o (2-D and 3-D) and TORO readers and writers, and
# the real-data checks that the optimiser reaches each benchmark's optimum.
add_library(loopmap_graph_io graph_file_keyframes.cc graph_file_parsing.cc se2_graph_io.cc
  se3_graph_io.cc)
add_library(loopmap::graph_io ALIAS loopmap_graph_io)
target_link_libraries(loopmap_graph_io
  PUBLIC loopmap::optimizer absl::status absl::statusor
  PRIVATE absl::strings absl::str_format absl::flat_hash_map)

loopmap_test(se2_graph_io_test SOURCES se2_graph_io_test.cc
  LIBS loopmap::graph_io LABELS unit)
loopmap_test(graph_file_keyframes_test SOURCES graph_file_keyframes_test.cc
  LIBS loopmap::graph_io LABELS unit)
loopmap_test(se3_graph_io_test SOURCES se3_graph_io_test.cc
  LIBS loopmap::graph_io LABELS eval)
# Real benchmark graphs from LOOPMAP_DATA: intel and M3500 are fast (unit);
# city10000 and manhattan are slower (eval).
loopmap_test(standard_graphs_test SOURCES standard_graphs_test.cc
  LIBS loopmap::graph_io LABELS unit)
loopmap_test(standard_graphs_eval_test SOURCES standard_graphs_eval_test.cc
  LIBS loopmap::graph_io LABELS eval)
loopmap_test(robust_m3500_eval_test SOURCES robust_m3500_eval_test.cc
  LIBS loopmap::graph_io LABELS eval)
