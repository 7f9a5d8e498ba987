# Records and edits shared by every engine part and by storage.
add_library(loopmap_records map_edit.cc)
add_library(loopmap::records ALIAS loopmap_records)
target_link_libraries(loopmap_records PUBLIC loopmap::base PRIVATE absl::strings)

add_subdirectory(appearance)
add_subdirectory(verification)
add_subdirectory(graph)
add_subdirectory(detection)
add_subdirectory(planning)
add_subdirectory(engine)
