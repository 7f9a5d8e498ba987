# Each benchmark prints JSON (Google Benchmark's --benchmark_format=json, or its
# own JSON for end-to-end harnesses) and measures a baseline in the same run.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/haar_query_bench.cc)
  add_executable(haar_query_bench haar_query_bench.cc)
  target_link_libraries(haar_query_bench PRIVATE loopmap::appearance benchmark::benchmark)
endif()
