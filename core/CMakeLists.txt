add_subdirectory(appearance)
add_subdirectory(verification)
add_subdirectory(graph)
add_subdirectory(detection)
