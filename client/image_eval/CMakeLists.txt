# owned by the camera bag-of-words work; targets: loopmap_image_eval_lib,
# loopmap_image_eval
# Loop-closure precision/recall on real image sequences (RTAB-Map samples):
# Haar and bag-of-words retrieval, alone and with perspective verification.
find_package(nlohmann_json 3 REQUIRED)
add_library(loopmap_image_eval_lib image_eval.cc pr_metrics.cc pr_plot.cc)
add_library(loopmap::image_eval ALIAS loopmap_image_eval_lib)
target_link_libraries(loopmap_image_eval_lib
  PUBLIC loopmap::bow loopmap::perspective_verifier loopmap::detection absl::status absl::statusor
         opencv_core
  PRIVATE loopmap::appearance loopmap::verification opencv_imgcodecs opencv_imgproc
          absl::str_format absl::strings nlohmann_json::nlohmann_json)

add_executable(loopmap_image_eval image_eval_main.cc)
target_link_libraries(loopmap_image_eval PRIVATE loopmap::image_eval opencv_imgcodecs
                      absl::strings absl::str_format loopmap::flags CLI11::CLI11)

loopmap_test(pr_metrics_test SOURCES pr_metrics_test.cc LIBS loopmap::image_eval LABELS unit)
loopmap_test(image_eval_test SOURCES image_eval_test.cc LIBS loopmap::image_eval LABELS unit)
loopmap_test(image_eval_rtabmap_test SOURCES image_eval_rtabmap_test.cc
  LIBS loopmap::image_eval LABELS eval)
