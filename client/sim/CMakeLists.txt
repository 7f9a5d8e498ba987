# Synthetic-world simulator: worlds, rendering, odometry noise, keyframe logs.
add_library(loopmap_sim
  frontier_headings.cc
  named_worlds.cc
  odometry_noise.cc
  renderer.cc
  route.cc
  run_picture.cc
  sim_robot.cc
  simulator.cc
  steering.cc
  wall_texture.cc
  world.cc
  world_map.cc)
add_library(loopmap::sim ALIAS loopmap_sim)
# opencv_core is PUBLIC because Panorama and WallTexture expose cv::Mat.
target_link_libraries(loopmap_sim
  PUBLIC loopmap::base loopmap::keyframe_log absl::status absl::statusor opencv_core
  PRIVATE absl::strings absl::str_format opencv_imgproc opencv_imgcodecs)
target_include_directories(loopmap_sim PUBLIC ${OpenCV_INCLUDE_DIRS})

foreach(test wall_texture_test world_test route_test renderer_test odometry_noise_test
             simulator_test world_map_test frontier_headings_test steering_test sim_robot_test
             run_picture_test)
  loopmap_test(${test}
    SOURCES ${test}.cc
    LIBS loopmap::sim GTest::gmock absl::strings absl::str_format opencv_imgproc opencv_imgcodecs
         opencv_features2d
    LABELS unit)
endforeach()

# Writes a panorama, a world map and a short log to a directory for eyeballing.
find_package(nlohmann_json 3 REQUIRED)
add_executable(loopmap_sim_preview sim_preview_main.cc)
target_link_libraries(loopmap_sim_preview PRIVATE loopmap::sim opencv_imgcodecs absl::strings
                      nlohmann_json::nlohmann_json loopmap::flags CLI11::CLI11)

# The closed-loop robot of `loopmap sim`: the simulator driven by the server's
# acks over MapClient (so it needs the wire API, which loopmap_sim does not).
add_library(loopmap_sim_robot closed_loop_run.cc lockstep_stream.cc)
add_library(loopmap::sim_robot ALIAS loopmap_sim_robot)
target_link_libraries(loopmap_sim_robot
  PUBLIC loopmap::sim loopmap::client loopmap::proto absl::status absl::statusor
  PRIVATE absl::strings opencv_imgcodecs)

loopmap_test(closed_loop_run_test
  SOURCES closed_loop_run_test.cc
  LIBS loopmap::sim_robot GTest::gmock
  LABELS unit)
