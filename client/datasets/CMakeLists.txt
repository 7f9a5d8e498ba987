# owned by the laser work; targets: loopmap_datasets, loopmap_laser_eval,
# scan_context_bench.
# Readers for real recorded datasets (CARMEN laser logs), keyframe selection,
# and conversion to the keyframe log that `loopmap replay` streams.
find_package(ZLIB REQUIRED)

add_library(loopmap_datasets
  carmen_reader.cc
  carmen_keyframe_log.cc
  keyframe_selector.cc)
add_library(loopmap::datasets ALIAS loopmap_datasets)
target_link_libraries(loopmap_datasets
  PUBLIC loopmap::base loopmap::keyframe_log absl::status absl::statusor
  PRIVATE ZLIB::ZLIB absl::strings absl::str_format)

loopmap_test(carmen_reader_test SOURCES carmen_reader_test.cc
  LIBS loopmap::datasets LABELS unit)
loopmap_test(keyframe_selector_test SOURCES keyframe_selector_test.cc
  LIBS loopmap::datasets LABELS unit)
loopmap_test(carmen_keyframe_log_test SOURCES carmen_keyframe_log_test.cc
  LIBS loopmap::datasets LABELS unit)
