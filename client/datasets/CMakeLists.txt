# owned by the laser work; targets: loopmap_datasets, loopmap_laser_eval,
# scan_context_bench.
# Readers for real recorded datasets (CARMEN laser logs), keyframe selection,
# and conversion to the keyframe log that `loopmap replay` streams.
find_package(ZLIB REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

add_library(loopmap_datasets
  carmen_reader.cc
  carmen_keyframe_log.cc
  fleet_split.cc
  keyframe_selector.cc
  odometry_drift.cc
  kitti_reader.cc
  text_fields.cc
  velodyne_scan.cc)
add_library(loopmap::datasets ALIAS loopmap_datasets)
target_link_libraries(loopmap_datasets
  PUBLIC loopmap::base loopmap::keyframe_log absl::status absl::statusor absl::span
  PRIVATE ZLIB::ZLIB absl::strings absl::str_format absl::flat_hash_map)

loopmap_test(carmen_reader_test SOURCES carmen_reader_test.cc
  LIBS loopmap::datasets ZLIB::ZLIB absl::strings absl::str_format LABELS unit)
loopmap_test(keyframe_selector_test SOURCES keyframe_selector_test.cc
  LIBS loopmap::datasets LABELS unit)
loopmap_test(odometry_drift_test SOURCES odometry_drift_test.cc
  LIBS loopmap::datasets LABELS unit)
loopmap_test(fleet_split_test SOURCES fleet_split_test.cc
  LIBS loopmap::datasets LABELS unit)
loopmap_test(carmen_keyframe_log_test SOURCES carmen_keyframe_log_test.cc
  LIBS loopmap::datasets LABELS unit)
# KITTI poses / times / SSC pairs, and Velodyne clouds as planar scans; the
# real-data cases (LOOPMAP_DATA/kitti, RealData in their names, so eval) fail
# when it is absent.
loopmap_test(kitti_reader_test SOURCES kitti_reader_test.cc
  LIBS loopmap::datasets absl::str_format LABELS unit)
loopmap_test(velodyne_scan_test SOURCES velodyne_scan_test.cc
  LIBS loopmap::datasets loopmap::scan_descriptor loopmap::icp2d LABELS unit)

# Loop-closure evaluation of the laser pipeline on CARMEN logs (library for
# tests, loopmap_laser_eval for the command line).
add_library(loopmap_laser_loop_eval laser_loop_eval.cc)
add_library(loopmap::laser_loop_eval ALIAS loopmap_laser_loop_eval)
target_link_libraries(loopmap_laser_loop_eval
  PUBLIC loopmap::datasets loopmap::scan_descriptor loopmap::icp2d
  PRIVATE nlohmann_json::nlohmann_json)

add_executable(loopmap_laser_eval ${PROJECT_SOURCE_DIR}/tools/laser_eval_main.cc)
target_link_libraries(loopmap_laser_eval PRIVATE loopmap::laser_loop_eval opencv_core
                      opencv_imgproc opencv_imgcodecs absl::strings loopmap::flags CLI11::CLI11)
target_include_directories(loopmap_laser_eval PRIVATE ${OpenCV_INCLUDE_DIRS})

loopmap_test(laser_loop_eval_test SOURCES laser_loop_eval_test.cc
  LIBS loopmap::laser_loop_eval LABELS unit)
# Whole logs take too long for the fast suite: eval, not unit.
loopmap_test(laser_loop_eval_real_test SOURCES laser_loop_eval_real_test.cc
  LIBS loopmap::laser_loop_eval LABELS eval)

# bench/scan_context_bench.cc: retrieval at 1k-100k nodes, ICP per pair (JSON).
if(LOOPMAP_BUILD_BENCH)
  add_executable(scan_context_bench ${PROJECT_SOURCE_DIR}/bench/scan_context_bench.cc)
  target_link_libraries(scan_context_bench PRIVATE loopmap::datasets loopmap::scan_descriptor
                        loopmap::icp2d loopmap::detection benchmark::benchmark)
endif()
