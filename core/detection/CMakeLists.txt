# Retrieval + decision frameworks that turn a keyframe into closure candidates.
add_library(loopmap_detection
  bayes_loop_filter.cc bow_detector.cc laser_detector.cc pose_consistency.cc proposed_loop_gate.cc rank_based_detector.cc rank_based_options.cc)
add_library(loopmap::detection ALIAS loopmap_detection)
target_link_libraries(loopmap_detection
  PUBLIC loopmap::appearance loopmap::verification loopmap::graph loopmap::records
         loopmap::scan_descriptor loopmap::icp2d loopmap::bow loopmap::perspective_verifier
         loopmap::panorama_registration
         Eigen3::Eigen)
loopmap_test(bayes_loop_filter_test SOURCES bayes_loop_filter_test.cc LIBS loopmap::detection LABELS unit)
loopmap_test(proposed_loop_gate_test SOURCES proposed_loop_gate_test.cc LIBS loopmap::detection LABELS unit)
