# libFuzzer targets for request validation and the keyframe-log reader.
# libFuzzer needs clang: configure a separate build with
#   -DCMAKE_CXX_COMPILER=clang++ -DLOOPMAP_SANITIZE="fuzzer-no-link;address;undefined"
# (the second flag instruments the libraries too, so coverage guides the
# fuzzer through them), then run e.g.
#   build-fuzz/bin/keyframe_request_fuzzer -max_total_time=60 CORPUS_DIR
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  add_executable(keyframe_request_fuzzer keyframe_request_fuzzer.cc)
  target_compile_options(keyframe_request_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(keyframe_request_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(keyframe_request_fuzzer PRIVATE loopmap::server absl::strings)

  add_executable(keyframe_log_fuzzer keyframe_log_fuzzer.cc)
  target_compile_options(keyframe_log_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(keyframe_log_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(keyframe_log_fuzzer PRIVATE loopmap::keyframe_log)
endif()
