// RawSqliteInsert: the floor under ingest_bench's numbers, raw SQLite on the
// same disk. A table (id INTEGER PRIMARY KEY, data BLOB) in WAL mode, rows of
// 1 KiB incompressible bytes inserted through one cached prepared statement,
// `rows_per_txn` per BEGIN IMMEDIATE ... COMMIT (with synchronous=FULL, one
// fsync of the WAL per commit).
#ifndef LOOPMAP_BENCH_INGEST_BASELINE_H_
#define LOOPMAP_BENCH_INGEST_BASELINE_H_

#include <string>

#include "absl/status/statusor.h"

namespace loopmap::bench {

struct BaselineResult {
  int rows_per_txn = 0;
  int rows = 0;
  double seconds = 0.0;
  double rows_per_s() const { return rows / seconds; }
};

absl::StatusOr<BaselineResult> RawSqliteInsert(const std::string& path, bool full_sync,
                                               int rows_per_txn, int rows);

}  // namespace loopmap::bench

#endif  // LOOPMAP_BENCH_INGEST_BASELINE_H_
