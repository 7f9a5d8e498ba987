# owned by the laser work; targets: loopmap_icp2d
# Point-to-line ICP between 2-D laser scans with a registration covariance
# (ALGORITHMS.md 5.2-5.3). Eigen is in the public header (Matrix3d results).
add_library(loopmap_icp2d icp2d.cc)
add_library(loopmap::icp2d ALIAS loopmap_icp2d)
target_link_libraries(loopmap_icp2d
  PUBLIC loopmap::base Eigen3::Eigen absl::status absl::span
  PRIVATE absl::flat_hash_map absl::strings absl::str_format)

loopmap_test(icp2d_test SOURCES icp2d_test.cc LIBS loopmap::icp2d LABELS unit)
