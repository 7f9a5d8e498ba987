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

# The C++ client of MapService and the dataset sources that feed it.
add_library(loopmap_client map_client.cc keyframe_log_source.cc)
add_library(loopmap::client ALIAS loopmap_client)
target_link_libraries(loopmap_client
  PUBLIC loopmap::proto loopmap::keyframe_log absl::status absl::statusor
  PRIVATE absl::str_format)
add_subdirectory(graph_io)
add_subdirectory(datasets)
add_subdirectory(tuc)
add_subdirectory(image_eval)
add_subdirectory(python)
