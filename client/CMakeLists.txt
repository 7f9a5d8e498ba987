# Robot-side formats (the keyframe log) and the synthetic-world simulator that
# writes them.
add_library(loopmap_keyframe_log keyframe_log.cc)
add_library(loopmap::keyframe_log ALIAS loopmap_keyframe_log)
target_link_libraries(loopmap_keyframe_log PUBLIC loopmap::base absl::status absl::statusor
                      PRIVATE absl::strings)

loopmap_test(keyframe_log_test
  SOURCES keyframe_log_test.cc
  LIBS loopmap::keyframe_log absl::strings GTest::gmock
  LABELS unit)

add_subdirectory(sim)
