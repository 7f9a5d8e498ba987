# Tests that span modules: integration tests against the real loopmapd and
# loopmap binaries over loopback sockets, and libFuzzer targets for request
# validation and the keyframe-log reader. Unit tests live beside their sources.

find_package(nlohmann_json 3 REQUIRED)

add_subdirectory(testing)

# The integration tests start bin/loopmapd and bin/loopmap; building a test
# builds them too.
foreach(test durability_test bad_input_test cli_test restoration_crash_test)
  loopmap_test(${test}
    SOURCES ${test}.cc
    LIBS loopmap::integration_testing loopmap::client loopmap::keyframe_log
         nlohmann_json::nlohmann_json opencv_core opencv_imgcodecs absl::strings
         absl::str_format
    LABELS integration)
  add_dependencies(${test} loopmapd loopmap faulty_loopmapd)
endforeach()

# The closed-loop simulated robot (`loopmap sim`) against the real server.
loopmap_test(sim_test
  SOURCES integration/sim_test.cc
  LIBS loopmap::integration_testing nlohmann_json::nlohmann_json opencv_core opencv_imgcodecs
       absl::strings
  LABELS integration)
add_dependencies(sim_test loopmapd loopmap)

# make demo's run (simulate + replay into the real server): validated closures
# re-registered, the map's accuracy.
loopmap_test(demo_run_test
  SOURCES integration/demo_run_test.cc
  LIBS loopmap::integration_testing nlohmann_json::nlohmann_json absl::strings
  LABELS integration)
add_dependencies(demo_run_test loopmapd loopmap)

# Tokens, roles, scopes and TLS through the real binaries.
loopmap_test(auth_test
  SOURCES integration/auth_test.cc
  LIBS loopmap::integration_testing loopmap::client nlohmann_json::nlohmann_json absl::strings
       PkgConfig::HTTPLIB
  LABELS integration)
add_dependencies(auth_test loopmapd loopmap)

# loopmapd --http: JSON API, rollback, bad input, /metrics, with a real HTTP client.
loopmap_test(http_test
  SOURCES integration/http_test.cc
  LIBS loopmap::integration_testing loopmap::client nlohmann_json::nlohmann_json absl::strings
       PkgConfig::HTTPLIB
  LABELS integration)
add_dependencies(http_test loopmapd loopmap)

# `loopmap import` of g2o files into the real server.
loopmap_test(import_test
  SOURCES integration/import_test.cc
  LIBS loopmap::integration_testing nlohmann_json::nlohmann_json absl::str_format
  LABELS integration)
add_dependencies(import_test loopmapd loopmap)

# `loopmap optimize --robust` of a g2o file with false loops (no server use).
loopmap_test(optimize_test
  SOURCES integration/optimize_test.cc
  LIBS loopmap::integration_testing nlohmann_json::nlohmann_json absl::str_format opencv_core
       opencv_imgcodecs
  LABELS integration)
add_dependencies(optimize_test loopmap)

# The paper's Experiments 1 and 2, pinned to worlds and seeds.
loopmap_test(paper_experiments_test
  SOURCES integration/paper_experiments_test.cc
  LIBS loopmap::integration_testing nlohmann_json::nlohmann_json absl::strings
  LABELS integration)
add_dependencies(paper_experiments_test loopmapd loopmap)

# ... over 20 seeds of the aliased-near world: `make eval`.
loopmap_test(sim_eval_test
  SOURCES eval/sim_eval_test.cc
  LIBS loopmap::integration_testing nlohmann_json::nlohmann_json absl::strings absl::str_format
  LABELS eval)
add_dependencies(sim_eval_test loopmapd loopmap)

# Real-data evaluations through the real server: `make eval`.
foreach(test tuc_eval_test carmen_eval_test fleet_eval_test)
  loopmap_test(${test}
    SOURCES ${test}.cc
    LIBS loopmap::integration_testing
    LABELS eval)
  add_dependencies(${test} loopmapd loopmap)
endforeach()

# Every binary's command line: --help with defaults, unknown flags and
# malformed values refused by name (nothing runs). The benchmarks only when
# they are built.
loopmap_test(flags_test
  SOURCES flags_test.cc
  LIBS loopmap::integration_testing absl::strings
  LABELS integration)
add_dependencies(flags_test loopmapd faulty_loopmapd loopmap loopmap_laser_eval
                 loopmap_image_eval loopmap_sim_preview)
if(LOOPMAP_BUILD_BENCH)
  target_compile_definitions(flags_test PRIVATE LOOPMAP_FLAGS_TEST_BENCHES)
  add_dependencies(flags_test haar_query_bench bow_bench camera_detection_bench robust_bench
                   robust_graphs_bench
                   pose_graph_bench panorama_registration_bench server_backend_bench
                   incremental_update_bench ingest_bench laser_keyframe_bench
                   sqlite_insert_bench rollback_bench)
endif()

add_subdirectory(fuzz)
