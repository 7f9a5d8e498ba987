add_library(loopmap_base clock.cc fault_injection.cc)
add_library(loopmap::base ALIAS loopmap_base)
target_include_directories(loopmap_base PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(loopmap_base PUBLIC absl::status absl::statusor absl::strings absl::str_format absl::hash)

# json_number.h is header only (nlohmann): the benchmarks' and evaluations'
# JSON reports.
find_package(nlohmann_json 3 REQUIRED)
loopmap_test(json_number_test SOURCES json_number_test.cc
  LIBS loopmap::base nlohmann_json::nlohmann_json LABELS unit)
