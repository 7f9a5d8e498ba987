# Each benchmark prints JSON (Google Benchmark's --benchmark_format=json, or its
# own JSON for end-to-end harnesses, built with nlohmann: base/json_number.h)
# and measures a baseline in the same run.
find_package(nlohmann_json 3 REQUIRED)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/haar_query_bench.cc)
  add_executable(haar_query_bench haar_query_bench.cc)
  target_link_libraries(haar_query_bench PRIVATE loopmap::appearance benchmark::benchmark
                        loopmap::flags CLI11::CLI11)
endif()

# End-to-end ingest: an in-process loopmapd (gRPC + SQLite) fed by a forked
# client over loopback TCP, beside raw SQLite inserts of the same rows.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/ingest_bench.cc)
  add_executable(ingest_bench
    ingest_bench.cc
    ingest_baseline.cc
    ingest_client.cc
    ingest_run.cc
    ingest_server.cc
    ingest_stages.cc
    ingest_workload.cc)
  target_link_libraries(ingest_bench PRIVATE loopmap::server loopmap::client SQLite::SQLite3
                        opencv_imgcodecs opencv_imgproc absl::strings absl::str_format
                        nlohmann_json::nlohmann_json loopmap::flags CLI11::CLI11)
  # A fleet at once: 1-16 robots into one map and into a map each, against
  # one robot and against the same robots one after another.
  add_executable(fleet_ingest_bench
    fleet_ingest_bench.cc
    ingest_client.cc
    ingest_run.cc
    ingest_server.cc
    ingest_workload.cc)
  target_link_libraries(fleet_ingest_bench PRIVATE loopmap::server loopmap::client
                        opencv_imgcodecs opencv_imgproc absl::strings absl::str_format
                        nlohmann_json::nlohmann_json loopmap::flags CLI11::CLI11)
endif()

# What a token check costs, alone and in a gRPC call, against auth off.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/auth_bench.cc)
  add_executable(auth_bench auth_bench.cc ingest_server.cc)
  target_link_libraries(auth_bench PRIVATE loopmap::server loopmap::client absl::strings
                        nlohmann_json::nlohmann_json loopmap::flags CLI11::CLI11)
endif()

# SE(2) pose-graph optimisation on the standard graphs (LOOPMAP_DATA), loopmap's
# optimiser beside a plain Ceres solve of the same problem.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/pose_graph_bench.cc)
  add_executable(pose_graph_bench pose_graph_bench.cc)
  target_link_libraries(pose_graph_bench PRIVATE loopmap::graph_io loopmap::optimizer Ceres::ceres
                        nlohmann_json::nlohmann_json loopmap::flags CLI11::CLI11)
endif()

# Robust back end on M3500 with injected false loops: RejectOutlierLoops (DCS
# and GNC-TLS) against plain least squares of the same graph, in one run.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/robust_bench.cc)
  add_executable(robust_bench robust_bench.cc)
  target_link_libraries(robust_bench PRIVATE loopmap::graph_io loopmap::optimizer
                        nlohmann_json::nlohmann_json loopmap::flags CLI11::CLI11)
endif()

# The robust back end on every 2-D dev pose graph, as given and with injected
# false loops, against the clean solve of each, in one run.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/robust_graphs_bench.cc)
  add_executable(robust_graphs_bench robust_graphs_bench.cc)
  target_link_libraries(robust_graphs_bench PRIVATE loopmap::graph_io loopmap::optimizer
                        nlohmann_json::nlohmann_json loopmap::flags CLI11::CLI11)
endif()

# Restoration (rollback + replay of 10 inputs) at 1k/10k/100k nodes through a
# real session on SQLite, beside reloading the map and re-optimising it.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/rollback_bench.cc)
  add_executable(rollback_bench rollback_bench.cc)
  target_link_libraries(rollback_bench PRIVATE loopmap::server loopmap::optimizer
                        nlohmann_json::nlohmann_json absl::strings
                        loopmap::flags CLI11::CLI11)
endif()

# Camera bag-of-words workloads: synthetic bags with the real samples'
# statistics (bow_workload), the index query at 1k/10k/100k nodes against
# brute force (bow_bench), and one camera keyframe's detection + verification
# against brute-force retrieval with the same verification
# (camera_detection_bench).
add_library(loopmap_bench_bow_workload STATIC bow_workload.cc)
target_link_libraries(loopmap_bench_bow_workload PUBLIC loopmap::bow loopmap::verification
                      opencv_imgcodecs)
add_executable(bow_bench bow_bench.cc)
target_link_libraries(bow_bench PRIVATE loopmap_bench_bow_workload benchmark::benchmark
                      loopmap::flags CLI11::CLI11)
add_executable(camera_detection_bench camera_detection_bench.cc log_log_svg.cc)
target_link_libraries(camera_detection_bench PRIVATE loopmap_bench_bow_workload
                      loopmap::detection absl::str_format nlohmann_json::nlohmann_json
                      loopmap::flags CLI11::CLI11)
# A panorama closure's metric pose (RANSAC + Umeyama on depth) against the
# position-only constraint, on simulator-rendered pairs.
add_executable(panorama_registration_bench panorama_registration_bench.cc log_log_svg.cc)
target_link_libraries(panorama_registration_bench PRIVATE loopmap::panorama_registration
                      loopmap::engine loopmap::sim absl::str_format nlohmann_json::nlohmann_json
                      loopmap::flags CLI11::CLI11)
loopmap_test(log_log_svg_test SOURCES log_log_svg_test.cc log_log_svg.cc
  LIBS loopmap::base absl::str_format LABELS unit)

# The server's update after each closure (a warm full re-solve today) on
# M3500 and city10000 streamed node by node, against a batch solve.
add_executable(incremental_update_bench incremental_update_bench.cc)
target_link_libraries(incremental_update_bench PRIVATE loopmap::graph_io loopmap::optimizer
                      loopmap::engine nlohmann_json::nlohmann_json
                      loopmap::flags CLI11::CLI11)

# The server's write path per keyframe (prepare, compute, apply) fed a
# standard pose graph as `loopmap import` does, Ceres vs incremental backend.
add_executable(server_backend_bench server_backend_bench.cc)
target_link_libraries(server_backend_bench PRIVATE loopmap::graph_io loopmap::engine
                      absl::strings nlohmann_json::nlohmann_json
                      loopmap::flags CLI11::CLI11)

# The engine's keyframe step on a real CARMEN log, with scan-registered
# odometry edges and (baseline, same run) with the odometry alone.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/laser_keyframe_bench.cc)
  add_executable(laser_keyframe_bench laser_keyframe_bench.cc)
  target_link_libraries(laser_keyframe_bench PRIVATE loopmap::datasets loopmap::engine
                        absl::strings absl::str_format nlohmann_json::nlohmann_json
                        loopmap::flags CLI11::CLI11)
endif()

# Defined in storage/ (beside the store it measures); its flags are CLI11 too.
if(TARGET sqlite_insert_bench)
  target_link_libraries(sqlite_insert_bench PRIVATE loopmap::flags CLI11::CLI11)
endif()
