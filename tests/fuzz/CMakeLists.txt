# libFuzzer targets: request validation, the decoder of stored feature blobs,
# the keyframe-log reader and the two real-file readers (g2o / TORO pose
# graphs, CARMEN laser logs). libFuzzer
# needs clang, so they build only in a clang tree; `make fuzz` configures one
# (the `fuzz` preset: every library instrumented with
# -fsanitize=fuzzer-no-link,address,undefined so coverage guides the fuzzer
# through them) and runs each target from its seed corpus in corpus/NAME.
# `make test` runs them for a bounded time too (tests/fuzz/run_fuzzers.sh).
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  add_custom_target(fuzzers)
  function(loopmap_fuzzer name)
    add_executable(${name} ${name}.cc)
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_libraries(${name} PRIVATE ${ARGN})
    add_dependencies(fuzzers ${name})
  endfunction()
  loopmap_fuzzer(keyframe_request_fuzzer loopmap::server absl::strings)
  loopmap_fuzzer(feature_codec_fuzzer loopmap::verification)
  loopmap_fuzzer(keyframe_log_fuzzer loopmap::keyframe_log)
  loopmap_fuzzer(se2_graph_fuzzer loopmap::graph_io absl::strings)
  loopmap_fuzzer(carmen_log_fuzzer loopmap::datasets absl::strings)
endif()
