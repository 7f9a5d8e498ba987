# loopmap::storage — the MapStore interface, its SQLite implementation and the
# in-memory fake. SQLite is linked PRIVATE: no public header includes it.

# migrations/*.sql -> embedded_migrations.cc, so loopmapd carries its schema.
file(GLOB LOOPMAP_MIGRATIONS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/migrations/*.sql)
set(LOOPMAP_EMBEDDED_MIGRATIONS ${CMAKE_CURRENT_BINARY_DIR}/embedded_migrations.cc)
add_custom_command(
  OUTPUT ${LOOPMAP_EMBEDDED_MIGRATIONS}
  COMMAND ${CMAKE_COMMAND} -DMIGRATIONS_DIR=${PROJECT_SOURCE_DIR}/migrations
          -DOUTPUT=${LOOPMAP_EMBEDDED_MIGRATIONS}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/sqlite/embed_migrations.cmake
  DEPENDS ${LOOPMAP_MIGRATIONS} ${CMAKE_CURRENT_SOURCE_DIR}/sqlite/embed_migrations.cmake
  COMMENT "Embedding schema migrations"
  VERBATIM)

find_package(nlohmann_json 3 REQUIRED)

add_library(loopmap_storage
  audit_thresholds_json.cc
  internal/batch_check.cc
  memory/memory_map_store.cc
  sqlite/record_codec.cc
  sqlite/schema_migrator.cc
  sqlite/sqlite_connection.cc
  sqlite/sqlite_edit_writer.cc
  sqlite/sqlite_map_reader.cc
  sqlite/sqlite_map_store.cc
  sqlite/sqlite_statement.cc
  sqlite/sqlite_token_store.cc
  whole_graph_read.cc
  ${LOOPMAP_EMBEDDED_MIGRATIONS})
add_library(loopmap::storage ALIAS loopmap_storage)
target_link_libraries(loopmap_storage
  PUBLIC loopmap::records loopmap::base absl::status absl::statusor absl::synchronization
         absl::base absl::core_headers
  PRIVATE SQLite::SQLite3 nlohmann_json::nlohmann_json absl::strings absl::str_format absl::flat_hash_map absl::function_ref)

loopmap_test(map_store_contract_test
  SOURCES map_store_contract_test.cc
  LIBS loopmap::storage absl::strings
  LABELS unit)
loopmap_test(map_store_history_contract_test
  SOURCES map_store_history_contract_test.cc
  LIBS loopmap::storage absl::strings
  LABELS unit)
loopmap_test(audit_thresholds_json_test
  SOURCES audit_thresholds_json_test.cc
  LIBS loopmap::storage
  LABELS unit)
loopmap_test(sqlite_map_store_test
  SOURCES sqlite/sqlite_map_store_test.cc
  LIBS loopmap::storage SQLite::SQLite3 absl::strings
  LABELS unit)
loopmap_test(sqlite_statement_test
  SOURCES sqlite/sqlite_statement_test.cc
  LIBS loopmap::storage SQLite::SQLite3
  LABELS unit)
loopmap_test(sqlite_token_store_test
  SOURCES sqlite/sqlite_token_store_test.cc
  LIBS loopmap::storage SQLite::SQLite3 absl::strings
  LABELS unit)
loopmap_test(memory_map_store_test
  SOURCES memory/memory_map_store_test.cc
  LIBS loopmap::storage
  LABELS unit)

if(LOOPMAP_BUILD_BENCH)
  add_executable(sqlite_insert_bench ${PROJECT_SOURCE_DIR}/bench/sqlite_insert_bench.cc)
  target_link_libraries(sqlite_insert_bench PRIVATE loopmap::storage SQLite::SQLite3
                        absl::strings nlohmann_json::nlohmann_json)
endif()
