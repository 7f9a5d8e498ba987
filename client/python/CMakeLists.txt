# The Python client: gRPC stubs generated from proto/ by Debian's protoc and
# grpc_python_plugin, beside a copy of the wrapper package, in
# <build>/python/loopmap (put <build>/python on PYTHONPATH). The pytest suite
# runs against a real loopmapd.
find_program(LOOPMAP_GRPC_PYTHON_PLUGIN grpc_python_plugin REQUIRED)
# Debian's interpreter, the one python3-grpcio, python3-protobuf and
# python3-pytest install into (not a python3 earlier on PATH).
find_program(LOOPMAP_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)

set(LOOPMAP_PYTHON_DIR ${CMAKE_BINARY_DIR}/python)
set(LOOPMAP_PROTO ${PROJECT_SOURCE_DIR}/proto/loopmap/v1/map_service.proto)
set(LOOPMAP_PYTHON_STUBS
  ${LOOPMAP_PYTHON_DIR}/loopmap/v1/map_service_pb2.py
  ${LOOPMAP_PYTHON_DIR}/loopmap/v1/map_service_pb2_grpc.py)
add_custom_command(
  OUTPUT ${LOOPMAP_PYTHON_STUBS} ${LOOPMAP_PYTHON_DIR}/loopmap/v1/__init__.py
  COMMAND ${CMAKE_COMMAND} -E make_directory ${LOOPMAP_PYTHON_DIR}/loopmap/v1
  COMMAND $<TARGET_FILE:protobuf::protoc> -I ${PROJECT_SOURCE_DIR}/proto
          --python_out=${LOOPMAP_PYTHON_DIR} --grpc_python_out=${LOOPMAP_PYTHON_DIR}
          --plugin=protoc-gen-grpc_python=${LOOPMAP_GRPC_PYTHON_PLUGIN}
          loopmap/v1/map_service.proto
  COMMAND ${CMAKE_COMMAND} -E touch ${LOOPMAP_PYTHON_DIR}/loopmap/v1/__init__.py
  DEPENDS ${LOOPMAP_PROTO}
  COMMENT "Generating the Python gRPC stubs"
  VERBATIM)

set(LOOPMAP_PYTHON_SOURCES loopmap/__init__.py loopmap/client.py)
set(LOOPMAP_PYTHON_COPIES)
foreach(source ${LOOPMAP_PYTHON_SOURCES})
  add_custom_command(
    OUTPUT ${LOOPMAP_PYTHON_DIR}/${source}
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/${source}
            ${LOOPMAP_PYTHON_DIR}/${source}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${source}
    VERBATIM)
  list(APPEND LOOPMAP_PYTHON_COPIES ${LOOPMAP_PYTHON_DIR}/${source})
endforeach()
add_custom_target(loopmap_python ALL DEPENDS ${LOOPMAP_PYTHON_STUBS} ${LOOPMAP_PYTHON_COPIES})

add_test(NAME python_client_test
  COMMAND ${LOOPMAP_PYTHON3} -m pytest -q -p no:cacheprovider
          --ignore=${CMAKE_CURRENT_SOURCE_DIR}/tests/test_audit_page.py
          ${CMAKE_CURRENT_SOURCE_DIR}/tests)
# The audit page in Debian's headless chromium, driven over DevTools
# (tests/devtools.py); screenshots in <build>/screenshots.
add_test(NAME audit_page_browser_test
  COMMAND ${LOOPMAP_PYTHON3} -m pytest -q -p no:cacheprovider
          ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_audit_page.py)
set_tests_properties(python_client_test audit_page_browser_test PROPERTIES
  LABELS integration
  TIMEOUT 300
  ENVIRONMENT "PYTHONPATH=${LOOPMAP_PYTHON_DIR}:${CMAKE_CURRENT_SOURCE_DIR}/tests;LOOPMAP_BIN_DIR=${CMAKE_BINARY_DIR}/bin;LOOPMAP_SOURCE_DIR=${PROJECT_SOURCE_DIR};LOOPMAP_SCREENSHOT_DIR=${CMAKE_BINARY_DIR}/screenshots")
