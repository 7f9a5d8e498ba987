# Active loop closing: navigation targets and headings (Lui & Jarvis §5.1).
add_library(loopmap_planning loop_closing_planner.cc)
add_library(loopmap::planning ALIAS loopmap_planning)
target_link_libraries(loopmap_planning PUBLIC loopmap::graph absl::status PRIVATE absl::str_format absl::flat_hash_map)
loopmap_test(loop_closing_planner_test SOURCES loop_closing_planner_test.cc
  LIBS loopmap::planning LABELS unit)
