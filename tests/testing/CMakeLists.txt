# Helpers for integration tests: child processes (loopmapd, the loopmap CLI),
# the gRPC health check, read-only SQLite probes and synthetic keyframes.
# real_data.h (where a dataset sits under LOOPMAP_DATA) is header-only and
# not in this library: any test or benchmark on real data includes it.
add_library(loopmap_integration_testing
  child_process.cc
  keyframe_factory.cc
  loopmapd_process.cc
  sqlite_probe.cc
  temp_dir.cc
  health.proto)
add_library(loopmap::integration_testing ALIAS loopmap_integration_testing)
target_link_libraries(loopmap_integration_testing
  PUBLIC loopmap::proto loopmap::base absl::status absl::statusor protobuf::libprotobuf
         gRPC::grpc++ opencv_core
  PRIVATE SQLite::SQLite3 absl::strings absl::str_format opencv_imgproc opencv_imgcodecs)
target_compile_definitions(loopmap_integration_testing
  PRIVATE LOOPMAP_TEST_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
target_include_directories(loopmap_integration_testing
  PUBLIC ${CMAKE_CURRENT_BINARY_DIR} ${OpenCV_INCLUDE_DIRS})
protobuf_generate(TARGET loopmap_integration_testing LANGUAGE cpp
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR})
protobuf_generate(TARGET loopmap_integration_testing LANGUAGE grpc
  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
  PLUGIN "protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>"
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR})

# loopmapd with a fault injector that kills it at a named point.
add_executable(faulty_loopmapd faulty_loopmapd_main.cc)
target_link_libraries(faulty_loopmapd PRIVATE loopmap::server CLI11::CLI11)
