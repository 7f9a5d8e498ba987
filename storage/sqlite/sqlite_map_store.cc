#include "storage/sqlite/sqlite_map_store.h"

#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "base/status_macros.h"
#include "storage/internal/batch_check.h"
#include "storage/sqlite/embedded_migrations.h"
#include "storage/sqlite/schema_migrator.h"
#include "storage/sqlite/sqlite_connection.h"
#include "storage/sqlite/sqlite_edit_writer.h"
#include "storage/sqlite/sqlite_map_reader.h"

namespace loopmap {

using sqlite_internal::Connection;
using sqlite_internal::StatementHandle;
using sqlite_internal::TransactionMode;
using sqlite_internal::VersionView;

namespace {

bool IsInMemory(const std::string& path) { return path.empty() || path == ":memory:"; }

absl::Status Annotate(const absl::Status& status, absl::string_view context) {
  if (status.ok()) return status;
  return absl::Status(status.code(), absl::StrCat(context, ": ", status.message()));
}

absl::Status ConfigureWriter(Connection& db, const std::string& path,
                             const SqliteOptions& options) {
  LM_RETURN_IF_ERROR(db.Exec("PRAGMA foreign_keys = ON"));
  LM_ASSIGN_OR_RETURN(const std::string mode, db.QueryText("PRAGMA journal_mode = WAL"));
  if (!IsInMemory(path) && mode != "wal") {
    return absl::FailedPreconditionError(absl::StrCat(path, ": cannot use WAL journal mode (got \"",
                                                      mode, "\"); is the file system local?"));
  }
  return db.Exec(options.synchronous == SqliteOptions::Synchronous::kFull
                     ? "PRAGMA synchronous = FULL"
                     : "PRAGMA synchronous = NORMAL");
}

}  // namespace

absl::Status SqliteOptions::Validate() const {
  if (busy_timeout_ms < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("SqliteOptions.busy_timeout_ms must be >= 0, got ", busy_timeout_ms));
  }
  return absl::OkStatus();
}

SqliteMapStore::SqliteMapStore(const SqliteOptions& options)
    : clock_(options.clock), faults_(options.faults) {
  if (clock_ == nullptr) {
    owned_clock_ = std::make_unique<SystemClock>();
    clock_ = owned_clock_.get();
  }
}

SqliteMapStore::~SqliteMapStore() = default;

absl::StatusOr<std::unique_ptr<SqliteMapStore>> SqliteMapStore::Open(const std::string& path,
                                                                     const SqliteOptions& options) {
  LM_RETURN_IF_ERROR(options.Validate());
  std::unique_ptr<SqliteMapStore> store(new SqliteMapStore(options));
  LM_ASSIGN_OR_RETURN(
      std::unique_ptr<Connection> writer,
      Connection::Open(path, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, options.busy_timeout_ms));
  LM_RETURN_IF_ERROR(ConfigureWriter(*writer, path, options));
  LM_RETURN_IF_ERROR(
      sqlite_internal::MigrateSchema(*writer, sqlite_internal::EmbeddedMigrations()));
  if (!IsInMemory(path) && options.separate_read_connection) {
    LM_ASSIGN_OR_RETURN(std::unique_ptr<Connection> reader,
                        Connection::Open(path, SQLITE_OPEN_READONLY, options.busy_timeout_ms));
    LM_RETURN_IF_ERROR(reader->Exec("PRAGMA query_only = ON"));
    store->reader_ = std::make_unique<Guarded>();
    absl::MutexLock lock(&store->reader_->mu);
    store->reader_->db = std::move(reader);
  }
  {
    absl::MutexLock lock(&store->writer_.mu);
    store->writer_.db = std::move(writer);
  }
  return store;
}

absl::StatusOr<MapRecord> SqliteMapStore::CreateMap(const std::string& name,
                                                    const std::string& options) {
  if (name.empty()) return absl::InvalidArgumentError("map name must not be empty");
  MapRecord map;
  map.name = name;
  map.options = options;
  map.created_micros = clock_->NowMicros();
  absl::MutexLock lock(&writer_.mu);
  Connection& db = *writer_.db;
  absl::Status status = db.Transaction(TransactionMode::kImmediate, [&]() -> absl::Status {
    LM_ASSIGN_OR_RETURN(std::optional<MapRecord> existing,
                        sqlite_internal::FindMapByName(db, name));
    if (existing)
      return absl::AlreadyExistsError(absl::StrCat("map \"", name, "\" already exists"));
    LM_ASSIGN_OR_RETURN(
        StatementHandle insert,
        db.Prepare("INSERT INTO maps (name, created_micros, options) VALUES (?1, ?2, ?3)"));
    insert->BindText(1, name);
    insert->BindInt64(2, map.created_micros);
    insert->BindText(3, options);
    LM_RETURN_IF_ERROR(insert->Run());
    map.id = MapId(sqlite3_last_insert_rowid(db.raw()));
    return absl::OkStatus();
  });
  if (!status.ok()) return Annotate(status, absl::StrCat("create map \"", name, "\""));
  return map;
}

absl::Status SqliteMapStore::DeleteMap(MapId map) {
  absl::MutexLock lock(&writer_.mu);
  Connection& db = *writer_.db;
  absl::Status status = db.Transaction(TransactionMode::kImmediate, [&]() -> absl::Status {
    LM_RETURN_IF_ERROR(sqlite_internal::ReadMap(db, map).status());
    // Every table with a map_id column, so a later migration's table cannot
    // be forgotten; the foreign keys are checked at the commit, when the
    // rows that name each other are all gone (the order does not matter).
    LM_RETURN_IF_ERROR(db.Exec("PRAGMA defer_foreign_keys = ON"));
    std::vector<std::string> tables;
    {
      LM_ASSIGN_OR_RETURN(
          StatementHandle s,
          db.Prepare("SELECT m.name FROM sqlite_schema AS m WHERE m.type = 'table' AND "
                     "m.name != 'maps' AND EXISTS (SELECT 1 FROM pragma_table_info(m.name) "
                     "WHERE name = 'map_id') ORDER BY m.name"));
      while (true) {
        LM_ASSIGN_OR_RETURN(const bool row, s->Step());
        if (!row) break;
        tables.push_back(s->Text(0));
      }
      LM_RETURN_IF_ERROR(s->column_status());
    }
    tables.push_back("maps");
    for (const std::string& table : tables) {
      LM_ASSIGN_OR_RETURN(StatementHandle s,
                          db.Prepare(absl::StrCat("DELETE FROM ", table, " WHERE map_id = ?1")));
      s->BindInt64(1, map.value());
      LM_RETURN_IF_ERROR(Annotate(s->Run(), table));
    }
    return absl::OkStatus();
  });
  if (!status.ok()) return Annotate(status, absl::StrCat("delete map ", map.value()));
  return absl::OkStatus();
}

absl::StatusOr<std::vector<MapRecord>> SqliteMapStore::ListMaps() {
  Guarded& g = reads();
  absl::MutexLock lock(&g.mu);
  return sqlite_internal::ReadMaps(*g.db);
}

absl::StatusOr<MapRecord> SqliteMapStore::GetMap(const std::string& name) {
  Guarded& g = reads();
  absl::MutexLock lock(&g.mu);
  LM_ASSIGN_OR_RETURN(std::optional<MapRecord> map, sqlite_internal::FindMapByName(*g.db, name));
  if (!map) return absl::NotFoundError(absl::StrCat("map \"", name, "\" not found"));
  return *std::move(map);
}

absl::Status SqliteMapStore::Commit(MapId map, std::span<const JournaledEdit> batch) {
  LM_RETURN_IF_ERROR(storage_internal::CheckBatch(map, batch));
  if (batch.empty()) return absl::OkStatus();
  absl::MutexLock lock(&writer_.mu);
  Connection& db = *writer_.db;
  const absl::Status committed = db.Transaction(TransactionMode::kImmediate, [&] {
    LM_RETURN_IF_ERROR(sqlite_internal::WriteBatch(db, map, batch));
    return InjectFault(faults_, FaultPoint::kBeforeCommit);
  });
  return Annotate(committed.ok() ? InjectFault(faults_, FaultPoint::kAfterCommit) : committed,
                  absl::StrCat("commit of ", batch.size(), " inputs to map ", map.value()));
}

absl::StatusOr<LoadedMap> SqliteMapStore::LoadMap(MapId map) {
  Guarded& g = reads();
  absl::MutexLock lock(&g.mu);
  Connection& db = *g.db;
  LoadedMap loaded;
  absl::Status status = db.Transaction(TransactionMode::kDeferred, [&]() -> absl::Status {
    LM_ASSIGN_OR_RETURN(loaded.map, sqlite_internal::ReadMap(db, map));
    LM_ASSIGN_OR_RETURN(const VersionView view,
                        sqlite_internal::ResolveVersion(db, map, VersionId()));
    loaded.head = view.version;
    LM_ASSIGN_OR_RETURN(loaded.last_version, sqlite_internal::ReadLastVersion(db, map));
    LM_RETURN_IF_ERROR(sqlite_internal::ReadNodes(db, map, view, -1, -1, &loaded.nodes));
    LM_RETURN_IF_ERROR(sqlite_internal::ReadEdges(db, map, view, -1, -1, &loaded.edges));
    LM_RETURN_IF_ERROR(sqlite_internal::ReadDescriptors(db, map, view, &loaded.descriptors));
    LM_ASSIGN_OR_RETURN(loaded.closures, sqlite_internal::ReadClosures(db, map, std::nullopt));
    LM_ASSIGN_OR_RETURN(loaded.last_seq, sqlite_internal::ReadLastSeq(db, map));
    return absl::OkStatus();
  });
  if (!status.ok()) return Annotate(status, absl::StrCat("load map ", map.value()));
  return loaded;
}

absl::StatusOr<std::optional<JournalEntry>> SqliteMapStore::FindJournal(MapId map,
                                                                        const std::string& robot_id,
                                                                        int64_t seq) {
  Guarded& g = reads();
  absl::MutexLock lock(&g.mu);
  Connection& db = *g.db;
  std::optional<JournalEntry> entry;
  LM_RETURN_IF_ERROR(db.Transaction(TransactionMode::kDeferred, [&]() -> absl::Status {
    LM_RETURN_IF_ERROR(sqlite_internal::ReadMap(db, map).status());
    LM_ASSIGN_OR_RETURN(entry, sqlite_internal::ReadJournal(db, map, robot_id, seq));
    return absl::OkStatus();
  }));
  return entry;
}

absl::StatusOr<GraphPage> SqliteMapStore::ReadGraph(MapId map, const GraphPageRequest& request) {
  if (request.limit <= 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("graph page limit must be positive, got ", request.limit));
  }
  Guarded& g = reads();
  absl::MutexLock lock(&g.mu);
  Connection& db = *g.db;
  GraphPage page;
  LM_RETURN_IF_ERROR(db.Transaction(TransactionMode::kDeferred, [&]() -> absl::Status {
    LM_RETURN_IF_ERROR(sqlite_internal::ReadMap(db, map).status());
    LM_ASSIGN_OR_RETURN(const VersionView view,
                        sqlite_internal::ResolveVersion(db, map, request.version));
    page.version = view.version;
    // One row past the limit tells whether another page follows.
    const int64_t limit = static_cast<int64_t>(request.limit) + 1;
    constexpr int64_t kFirst = std::numeric_limits<int64_t>::min();
    LM_RETURN_IF_ERROR(sqlite_internal::ReadNodes(
        db, map, view, request.after_node ? request.after_node->value() : kFirst, limit,
        &page.nodes));
    if (request.with_edges) {
      LM_RETURN_IF_ERROR(sqlite_internal::ReadEdges(
          db, map, view, request.after_edge.value_or(kFirst), limit, &page.edges));
    }
    return absl::OkStatus();
  }));
  const size_t limit = static_cast<size_t>(request.limit);
  page.more_nodes = page.nodes.size() > limit;
  page.more_edges = page.edges.size() > limit;
  if (page.more_nodes) page.nodes.resize(limit);
  if (page.more_edges) page.edges.resize(limit);
  return page;
}

absl::StatusOr<std::vector<VersionRecord>> SqliteMapStore::ListVersions(MapId map) {
  Guarded& g = reads();
  absl::MutexLock lock(&g.mu);
  Connection& db = *g.db;
  std::vector<VersionRecord> versions;
  LM_RETURN_IF_ERROR(db.Transaction(TransactionMode::kDeferred, [&]() -> absl::Status {
    LM_RETURN_IF_ERROR(sqlite_internal::ReadMap(db, map).status());
    LM_ASSIGN_OR_RETURN(versions, sqlite_internal::ReadVersions(db, map));
    return absl::OkStatus();
  }));
  return versions;
}

absl::StatusOr<std::vector<ClosureRecord>> SqliteMapStore::ListClosures(MapId map) {
  Guarded& g = reads();
  absl::MutexLock lock(&g.mu);
  Connection& db = *g.db;
  std::vector<ClosureRecord> closures;
  LM_RETURN_IF_ERROR(db.Transaction(TransactionMode::kDeferred, [&]() -> absl::Status {
    LM_RETURN_IF_ERROR(sqlite_internal::ReadMap(db, map).status());
    LM_ASSIGN_OR_RETURN(closures, sqlite_internal::ReadClosures(db, map, std::nullopt));
    return absl::OkStatus();
  }));
  return closures;
}

absl::StatusOr<ClosureDetail> SqliteMapStore::GetClosure(MapId map, ClosureId id) {
  Guarded& g = reads();
  absl::MutexLock lock(&g.mu);
  Connection& db = *g.db;
  ClosureDetail detail;
  LM_RETURN_IF_ERROR(db.Transaction(TransactionMode::kDeferred, [&]() -> absl::Status {
    LM_RETURN_IF_ERROR(sqlite_internal::ReadMap(db, map).status());
    LM_ASSIGN_OR_RETURN(std::vector<ClosureRecord> closures,
                        sqlite_internal::ReadClosures(db, map, id));
    if (closures.empty()) {
      return absl::NotFoundError(
          absl::StrCat("closure ", id.value(), " of map ", map.value(), " not found"));
    }
    detail.closure = std::move(closures.front());
    LM_ASSIGN_OR_RETURN(detail.audit, sqlite_internal::ReadAudit(db, map, detail.closure.query));
    LM_ASSIGN_OR_RETURN(detail.transitions, sqlite_internal::ReadTransitions(db, map, id));
    return absl::OkStatus();
  }));
  return detail;
}

absl::StatusOr<std::vector<RestorationRecord>> SqliteMapStore::ListRestorations(MapId map) {
  Guarded& g = reads();
  absl::MutexLock lock(&g.mu);
  Connection& db = *g.db;
  std::vector<RestorationRecord> restorations;
  LM_RETURN_IF_ERROR(db.Transaction(TransactionMode::kDeferred, [&]() -> absl::Status {
    LM_RETURN_IF_ERROR(sqlite_internal::ReadMap(db, map).status());
    LM_ASSIGN_OR_RETURN(restorations, sqlite_internal::ReadRestorations(db, map));
    return absl::OkStatus();
  }));
  return restorations;
}

absl::StatusOr<std::vector<ApprovalRecord>> SqliteMapStore::ListApprovals(MapId map) {
  Guarded& g = reads();
  absl::MutexLock lock(&g.mu);
  Connection& db = *g.db;
  std::vector<ApprovalRecord> approvals;
  LM_RETURN_IF_ERROR(db.Transaction(TransactionMode::kDeferred, [&]() -> absl::Status {
    LM_RETURN_IF_ERROR(sqlite_internal::ReadMap(db, map).status());
    LM_ASSIGN_OR_RETURN(approvals, sqlite_internal::ReadApprovals(db, map));
    return absl::OkStatus();
  }));
  return approvals;
}

absl::Status SqliteMapStore::CheckIntegrity() {
  absl::MutexLock lock(&writer_.mu);
  Connection& db = *writer_.db;
  std::vector<std::string> problems;
  {
    LM_ASSIGN_OR_RETURN(StatementHandle s, db.Prepare("PRAGMA integrity_check"));
    while (true) {
      LM_ASSIGN_OR_RETURN(const bool row, s->Step());
      if (!row) break;
      std::string line = s->Text(0);
      if (line != "ok") problems.push_back(std::move(line));
    }
  }
  {
    LM_ASSIGN_OR_RETURN(StatementHandle s, db.Prepare("PRAGMA foreign_key_check"));
    while (true) {
      LM_ASSIGN_OR_RETURN(const bool row, s->Step());
      if (!row) break;
      problems.push_back(absl::StrCat("table ", s->Text(0), " row ",
                                      s->IsNull(1) ? std::string("?") : std::to_string(s->Int64(1)),
                                      " references a missing ", s->Text(2), " row"));
    }
  }
  if (problems.empty()) return absl::OkStatus();
  return absl::DataLossError(
      absl::StrCat(db.path(), " fails integrity checks: ", absl::StrJoin(problems, "; ")));
}

}  // namespace loopmap
