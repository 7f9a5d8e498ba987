# owned by the camera bag-of-words work; target: loopmap_bow (bow_bench is in bench/)
# ORB bag of words with a vocabulary grown from the map's own keyframes, an
# inverted tf-idf index and the bag codec.
add_library(loopmap_bow bow_vocabulary.cc bow_bag.cc bow_index.cc)
add_library(loopmap::bow ALIAS loopmap_bow)
target_link_libraries(loopmap_bow
  PUBLIC loopmap::base opencv_core absl::status absl::statusor absl::flat_hash_set
         absl::function_ref
  PRIVATE absl::str_format)
target_include_directories(loopmap_bow PUBLIC ${OpenCV_INCLUDE_DIRS})
# Query and BruteForceQuery must produce bit-identical doubles.
target_compile_options(loopmap_bow PRIVATE -ffp-contract=off)

loopmap_test(bow_vocabulary_test SOURCES bow_vocabulary_test.cc
  LIBS loopmap::bow loopmap::verification opencv_imgcodecs LABELS unit)
loopmap_test(bow_bag_test SOURCES bow_bag_test.cc LIBS loopmap::bow LABELS unit)
loopmap_test(bow_index_test SOURCES bow_index_test.cc LIBS loopmap::bow LABELS unit)

