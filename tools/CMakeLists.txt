# The loopmap CLI.
find_package(nlohmann_json 3 REQUIRED)
# tools/flags.h: CLI11 helpers shared by every binary's flags (header only).
add_library(loopmap_flags INTERFACE)
add_library(loopmap::flags ALIAS loopmap_flags)
target_include_directories(loopmap_flags INTERFACE ${PROJECT_SOURCE_DIR})
target_link_libraries(loopmap_flags INTERFACE CLI11::CLI11)

add_library(loopmap_tools
  fleet_stream.cc
  json_convert.cc
  map_render.cc
  optimize_command.cc
  read_commands.cc
  rollback_commands.cc
  replay_command.cc
  sim_command.cc
  sim_report.cc
  token_commands.cc
  trajectory_error.cc
  write_commands.cc)
add_library(loopmap::tools ALIAS loopmap_tools)
target_link_libraries(loopmap_tools
  PUBLIC loopmap::client loopmap::sim_robot loopmap::keyframe_log loopmap::tuc loopmap_datasets nlohmann_json::nlohmann_json
         loopmap::flags CLI11::CLI11
  PRIVATE loopmap::sim opencv_core opencv_imgproc opencv_imgcodecs absl::flat_hash_map)

target_link_libraries(loopmap_tools PRIVATE loopmap::graph_io loopmap::optimizer)

add_executable(loopmap loopmap_main.cc)
target_link_libraries(loopmap PRIVATE loopmap::tools CLI11::CLI11)

loopmap_test(sim_report_test SOURCES sim_report_test.cc LIBS loopmap::tools LABELS unit)
loopmap_test(fleet_stream_test SOURCES fleet_stream_test.cc LIBS loopmap::tools LABELS unit)
