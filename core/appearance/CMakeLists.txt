# owned by the appearance work; targets: loopmap_appearance
# Haar wavelet image signatures, their inverted-list index, and the image
# decoder for outside bytes.
add_library(loopmap_appearance
  haar_index.cc
  haar_signature.cc
  image_codec.cc
)
add_library(loopmap::appearance ALIAS loopmap_appearance)
# cv::Mat is in the public headers, so opencv_core is PUBLIC; the codecs and
# image processing stay private.
target_link_libraries(loopmap_appearance
  PUBLIC loopmap::base opencv_core absl::flat_hash_set absl::function_ref
  PRIVATE opencv_imgproc opencv_imgcodecs)
target_include_directories(loopmap_appearance PUBLIC ${OpenCV_INCLUDE_DIRS})
# HaarIndex::Query and HaarScore must produce bit-identical doubles; forbid
# FMA contraction so one call site cannot round differently from another.
target_compile_options(loopmap_appearance PRIVATE -ffp-contract=off)

loopmap_test(haar_signature_test
  SOURCES haar_signature_test.cc
  LIBS loopmap::appearance opencv_imgproc opencv_imgcodecs
  LABELS unit)
loopmap_test(haar_index_test
  SOURCES haar_index_test.cc
  LIBS loopmap::appearance
  LABELS unit)
loopmap_test(image_codec_test
  SOURCES image_codec_test.cc
  LIBS loopmap::appearance opencv_imgcodecs
  LABELS unit)
add_subdirectory(laser)
add_subdirectory(bow)
