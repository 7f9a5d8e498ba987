# Synthetic-world simulator: worlds, rendering, odometry noise, keyframe logs.
add_library(loopmap_sim
  named_worlds.cc
  odometry_noise.cc
  renderer.cc
  route.cc
  simulator.cc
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
             simulator_test world_map_test)
  loopmap_test(${test}
    SOURCES ${test}.cc
    LIBS loopmap::sim GTest::gmock absl::strings absl::str_format opencv_imgproc opencv_imgcodecs
         opencv_features2d
    LABELS unit)
endforeach()

# Writes a panorama, a world map and a short log to a directory for eyeballing.
add_executable(loopmap_sim_preview sim_preview_main.cc)
target_link_libraries(loopmap_sim_preview PRIVATE loopmap::sim opencv_imgcodecs absl::strings)
