# Local features of keyframe images (extract, persist, match) and geometric
# verification of panoramic loop-closure candidates. OpenCV core is public
# (ImageFeatures holds a cv::Mat); feature detection and image processing are
# private.
add_library(loopmap_verification
  descriptor_matcher.cc
  feature_codec.cc
  image_features.cc
  panorama_verifier.cc)
add_library(loopmap::verification ALIAS loopmap_verification)
target_link_libraries(loopmap_verification
  PUBLIC loopmap::base opencv_core absl::status absl::statusor absl::strings
  PRIVATE opencv_features2d opencv_imgproc)

loopmap_test(image_features_test SOURCES image_features_test.cc
  LIBS loopmap::verification opencv_imgproc LABELS unit)
loopmap_test(feature_codec_test SOURCES feature_codec_test.cc
  LIBS loopmap::verification opencv_imgproc LABELS unit)
loopmap_test(descriptor_matcher_test SOURCES descriptor_matcher_test.cc
  LIBS loopmap::verification opencv_imgproc opencv_imgcodecs LABELS unit)
loopmap_test(panorama_verifier_test SOURCES panorama_verifier_test.cc
  LIBS loopmap::verification opencv_imgproc LABELS unit)

add_subdirectory(laser)

# Geometric verification of ordinary (perspective) camera images: ratio-test
# matches + RANSAC fundamental matrix or homography.
add_library(loopmap_perspective_verifier perspective_verifier.cc)
add_library(loopmap::perspective_verifier ALIAS loopmap_perspective_verifier)
target_link_libraries(loopmap_perspective_verifier
  PUBLIC loopmap::verification absl::status absl::statusor
  PRIVATE opencv_calib3d absl::str_format)
loopmap_test(perspective_verifier_test SOURCES perspective_verifier_test.cc
  LIBS loopmap::perspective_verifier opencv_imgcodecs opencv_imgproc LABELS unit)

# Rigid 3-D registration (RANSAC + Umeyama) for keyframes with depth.
add_library(loopmap_rigid_registration rigid/rigid_registration.cc)
add_library(loopmap::rigid_registration ALIAS loopmap_rigid_registration)
target_link_libraries(loopmap_rigid_registration
  PUBLIC loopmap::base Eigen3::Eigen absl::status absl::statusor
  PRIVATE absl::str_format)
loopmap_test(rigid_registration_test SOURCES rigid/rigid_registration_test.cc
  LIBS loopmap::rigid_registration LABELS unit)

# Metric relative pose of two panoramas with per-column depth: verified
# matches -> planar points -> RANSAC + Umeyama.
add_library(loopmap_panorama_registration panorama_registration.cc)
add_library(loopmap::panorama_registration ALIAS loopmap_panorama_registration)
target_link_libraries(loopmap_panorama_registration
  PUBLIC loopmap::verification loopmap::rigid_registration
  PRIVATE absl::str_format)
loopmap_test(panorama_registration_test SOURCES panorama_registration_test.cc
  LIBS loopmap::panorama_registration LABELS unit)
