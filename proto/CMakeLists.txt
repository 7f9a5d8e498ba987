# Generated protobuf + gRPC code for the wire API.
add_library(loopmap_proto loopmap/v1/map_service.proto)
add_library(loopmap::proto ALIAS loopmap_proto)
target_link_libraries(loopmap_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
target_include_directories(loopmap_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
protobuf_generate(TARGET loopmap_proto LANGUAGE cpp IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR})
protobuf_generate(TARGET loopmap_proto LANGUAGE grpc
  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
  PLUGIN "protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>"
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR})
