cmake_minimum_required(VERSION 3.25)
project(loopmap VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(LOOPMAP_BUILD_BENCH "Build benchmarks in bench/" ON)
option(LOOPMAP_SANITIZE "Sanitizers to enable, e.g. address;undefined or thread" "")

add_compile_options(-Wall -Wextra -Wno-unused-parameter)
if(LOOPMAP_SANITIZE)
  string(REPLACE ";" "," _san "${LOOPMAP_SANITIZE}")
  add_compile_options(-fsanitize=${_san} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${_san})
endif()

find_package(Threads REQUIRED)
find_package(absl CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs features2d calib3d)
find_package(Ceres REQUIRED)
find_package(GTest REQUIRED)
if(LOOPMAP_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()

enable_testing()
include(GoogleTest)

# loopmap_test(NAME SOURCES... LIBS ... [LABELS ...]) adds one GoogleTest binary.
# Labels: "unit" (pure, fast), "integration" (real sockets/processes), "eval" (real data, slow).
# Test cases whose name contains "RealData" read datasets under LOOPMAP_DATA:
# whatever the binary's labels, they are listed as "eval" (`make eval`, which
# fails when the data is absent), so `make test` needs nothing outside the
# repository and never passes by skipping.
function(loopmap_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  if(NOT ARG_LABELS)
    set(ARG_LABELS unit)
  endif()
  # Sanitizer binaries are listed when ctest runs, not at build time: a
  # sanitizer runtime that trips at start-up must not delete the binary.
  set(_discovery POST_BUILD)
  if(LOOPMAP_SANITIZE)
    set(_discovery PRE_TEST)
  endif()
  # The environment goes through `cmake -E env` as the test's launcher:
  # gtest_discover_tests splits an ENVIRONMENT value at its semicolons, so
  # only the first variable would arrive.
  set_target_properties(${name} PROPERTIES CROSSCOMPILING_EMULATOR
    "${CMAKE_COMMAND};-E;env;LOOPMAP_DATA=${LOOPMAP_DATA_DIR};LOOPMAP_BIN_DIR=${CMAKE_BINARY_DIR}/bin;LOOPMAP_SOURCE_DIR=${CMAKE_SOURCE_DIR}")
  if("eval" IN_LIST ARG_LABELS)
    gtest_discover_tests(${name} DISCOVERY_MODE ${_discovery}
      PROPERTIES LABELS "${ARG_LABELS}"
      DISCOVERY_TIMEOUT 30)
  else()
    gtest_discover_tests(${name} DISCOVERY_MODE ${_discovery}
      TEST_FILTER "-*RealData*"
      PROPERTIES LABELS "${ARG_LABELS}"
      DISCOVERY_TIMEOUT 30)
    gtest_discover_tests(${name} DISCOVERY_MODE ${_discovery}
      TEST_FILTER "*RealData*"
      PROPERTIES LABELS eval
      DISCOVERY_TIMEOUT 30)
  endif()
endfunction()

# The real datasets `make eval` reads: the LOOPMAP_DATA environment variable
# at configure time if set, else a folder beside the checkout.
if(DEFINED ENV{LOOPMAP_DATA})
  set(_default_data "$ENV{LOOPMAP_DATA}")
else()
  set(_default_data "${CMAKE_SOURCE_DIR}/../shared/data")
endif()
set(LOOPMAP_DATA_DIR "${_default_data}" CACHE PATH "Real evaluation datasets")
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

add_subdirectory(proto)
add_subdirectory(base)
add_subdirectory(core)
add_subdirectory(storage)
add_subdirectory(server)
add_subdirectory(client)
add_subdirectory(tools)
add_subdirectory(tests)
if(LOOPMAP_BUILD_BENCH)
  add_subdirectory(bench)
endif()
