# The engine's write path: validate/prepare a keyframe, compute its edit, apply it.
add_library(loopmap_engine
  active_validation.cc
  canonical_panorama.cc
  closure_reregistration.cc
  engine_options.cc
  graph_correction.cc
  incremental_backend.cc
  keyframe_processor.cc
  input_directives.cc
  keyframe_step.cc
  map_engine.cc
  map_rebuild.cc
  map_state.cc
  prepare_keyframe.cc
  restoration.cc
  scan_codec.cc
  scan_odometry.cc)
add_library(loopmap::engine ALIAS loopmap_engine)
target_link_libraries(loopmap_engine
  PUBLIC loopmap::detection loopmap::appearance loopmap::verification loopmap::graph
         loopmap::optimizer loopmap::planning
         loopmap::records absl::flat_hash_map)

loopmap_test(prepare_keyframe_test SOURCES prepare_keyframe_test.cc
  LIBS loopmap::engine opencv_imgcodecs LABELS unit)
loopmap_test(keyframe_processor_test SOURCES keyframe_processor_test.cc
  LIBS loopmap::engine opencv_imgcodecs LABELS unit)
loopmap_test(scan_odometry_test SOURCES scan_odometry_test.cc LIBS loopmap::engine LABELS unit)
loopmap_test(scan_codec_test SOURCES scan_codec_test.cc LIBS loopmap::engine LABELS unit)
loopmap_test(incremental_backend_test SOURCES incremental_backend_test.cc
  LIBS loopmap::engine LABELS unit)
loopmap_test(map_engine_test SOURCES map_engine_test.cc LIBS loopmap::engine LABELS unit)
