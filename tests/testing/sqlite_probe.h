// Read-only looks into a loopmapd database file, independent of loopmap's
// storage code, so a test checks what is really on disk. Safe while loopmapd
// runs (WAL lets readers in) and after it was killed.
#ifndef LOOPMAP_TESTS_TESTING_SQLITE_PROBE_H_
#define LOOPMAP_TESTS_TESTING_SQLITE_PROBE_H_

#include <cstdint>
#include <filesystem>
#include <string>

#include "absl/status/statusor.h"

namespace loopmap::testing {

// The rows of PRAGMA integrity_check joined by '\n': exactly "ok" when sound.
absl::StatusOr<std::string> IntegrityCheck(const std::filesystem::path& db);

// The first column of the first row of `sql` (which must return one).
absl::StatusOr<int64_t> QueryInt64(const std::filesystem::path& db, const std::string& sql);

}  // namespace loopmap::testing

#endif  // LOOPMAP_TESTS_TESTING_SQLITE_PROBE_H_
