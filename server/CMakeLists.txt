# The gRPC adapter, per-map sessions (single writer) and loopmapd.
find_package(OpenSSL REQUIRED)
find_package(PkgConfig REQUIRED)
# Debian's cpp-httplib (a shared library, built with OpenSSL): a small C++
# HTTP(S) server with its own thread pool, no framework to adopt, and the
# same OpenSSL as the tokens and gRPC's TLS. (civetweb is C, with a C++
# wrapper that would be ours to maintain.)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)
find_package(nlohmann_json 3 REQUIRED)

# The audit page, embedded so loopmapd needs no files beside it.
set(LOOPMAP_EMBEDDED_PAGE ${CMAKE_CURRENT_BINARY_DIR}/embedded_audit_page.cc)
add_custom_command(
  OUTPUT ${LOOPMAP_EMBEDDED_PAGE}
  COMMAND ${CMAKE_COMMAND} -DINPUT=${CMAKE_CURRENT_SOURCE_DIR}/web/audit_page.html
          -DOUTPUT=${LOOPMAP_EMBEDDED_PAGE} -DNAME=kAuditPage
          -P ${CMAKE_CURRENT_SOURCE_DIR}/web/embed_page.cmake
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/web/audit_page.html
          ${CMAKE_CURRENT_SOURCE_DIR}/web/embed_page.cmake
  COMMENT "Embedding the audit page"
  VERBATIM)

add_library(loopmap_server
  auth/access_policy.cc
  auth/call_authorizer.cc
  auth/first_admin_token.cc
  auth/token_secret.cc
  closure_matches.cc
  http_api.cc
  http_reply.cc
  ${LOOPMAP_EMBEDDED_PAGE}
  map_options.cc
  map_registry.cc
  map_service.cc
  map_session.cc
  ordered_acks.cc
  proto_convert.cc
  server_metrics.cc
  store_history.cc
  stored_keyframe.cc
  token_service.cc
  loopmapd.cc)
add_library(loopmap::server ALIAS loopmap_server)
target_link_libraries(loopmap_server
  PUBLIC loopmap::engine loopmap::storage loopmap::proto loopmap::base Threads::Threads
  PRIVATE CLI11::CLI11 OpenSSL::Crypto PkgConfig::HTTPLIB nlohmann_json::nlohmann_json)

add_executable(loopmapd loopmapd_main.cc)
target_link_libraries(loopmapd PRIVATE loopmap::server CLI11::CLI11)

foreach(test access_policy token_secret first_admin_token)
  loopmap_test(${test}_test
    SOURCES auth/${test}_test.cc
    LIBS loopmap::server
    LABELS unit)
endforeach()
loopmap_test(map_session_test
  SOURCES map_session_test.cc
  LIBS loopmap::server
  LABELS unit)
loopmap_test(map_service_test
  SOURCES map_service_test.cc
  LIBS loopmap::server loopmap::client
  LABELS unit)
loopmap_test(approval_test
  SOURCES approval_test.cc
  LIBS loopmap::server
  LABELS unit)
loopmap_test(restoration_test
  SOURCES restoration_test.cc
  LIBS loopmap::server
  LABELS unit)
loopmap_test(loopmapd_test
  SOURCES loopmapd_test.cc
  LIBS loopmap::server CLI11::CLI11
  LABELS unit)
loopmap_test(map_options_test
  SOURCES map_options_test.cc
  LIBS loopmap::server
  LABELS unit)
loopmap_test(metric_closure_test
  SOURCES metric_closure_test.cc
  LIBS loopmap::server loopmap::sim
  LABELS unit)
