# The TUC SLAM dataset as a keyframe stream with robot-proposed loops.
add_library(loopmap_tuc tuc_run.cc)
add_library(loopmap::tuc ALIAS loopmap_tuc)
target_link_libraries(loopmap_tuc PUBLIC loopmap::base absl::status absl::statusor
                      PRIVATE absl::str_format)
loopmap_test(tuc_run_test SOURCES tuc_run_test.cc LIBS loopmap::tuc LABELS unit)
