# owned by the laser work; targets: loopmap_scan_descriptor
# Scan Context descriptors of 2-D laser scans and their ring-key kd-tree index
# (ALGORITHMS.md 5.1).
add_library(loopmap_scan_descriptor
  scan_context.cc
  scan_context_index.cc)
add_library(loopmap::scan_descriptor ALIAS loopmap_scan_descriptor)
target_link_libraries(loopmap_scan_descriptor
  PUBLIC loopmap::base absl::status absl::statusor absl::span absl::flat_hash_set
         absl::function_ref
  PRIVATE absl::strings)

loopmap_test(scan_context_test SOURCES scan_context_test.cc
  LIBS loopmap::scan_descriptor LABELS unit)
loopmap_test(scan_context_index_test SOURCES scan_context_index_test.cc
  LIBS loopmap::scan_descriptor LABELS unit)
