// Test and benchmark support: where a real dataset sits under LOOPMAP_DATA
// (docs/DESIGN.md §8 lists the folders). ctest sets LOOPMAP_DATA for every
// test (loopmap_test in the top-level CMakeLists.txt); bench/run_all.sh and
// .ci/run export it. There is no fallback location: an unset variable or a
// missing dataset is an error naming LOOPMAP_DATA and the path, so that a
// real-data test fails instead of passing without its data
// (`ASSERT_TRUE(path.ok()) << path.status();`) and a benchmark exits non-zero
// instead of measuring another workload.
//
// Header-only and free of GoogleTest, so the benchmarks include it too.
// Thread-safety: reads the environment only; safe while nothing sets it.
#ifndef LOOPMAP_TESTS_TESTING_REAL_DATA_H_
#define LOOPMAP_TESTS_TESTING_REAL_DATA_H_

#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"

namespace loopmap::testing {

// LOOPMAP_DATA/relative when LOOPMAP_DATA is set (and not empty) and that
// file or folder exists. Otherwise NOT_FOUND: "LOOPMAP_DATA is not set ..."
// or "LOOPMAP_DATA=/x has no relative (/x/relative is missing)".
inline absl::StatusOr<std::filesystem::path> RealDataPath(const std::string& relative) {
  const char* root = std::getenv("LOOPMAP_DATA");
  if (root == nullptr || *root == '\0') {
    return absl::NotFoundError(
        absl::StrCat("LOOPMAP_DATA is not set: point it at the folder of the real datasets "
                     "(docs/DESIGN.md §8), which must hold ",
                     relative));
  }
  std::filesystem::path path = std::filesystem::path(root) / relative;
  std::error_code error;
  if (!std::filesystem::exists(path, error)) {
    return absl::NotFoundError(absl::StrCat("LOOPMAP_DATA=", root, " has no ", relative, " (",
                                            path.string(), " is missing)"));
  }
  return path;
}

}  // namespace loopmap::testing

#endif  // LOOPMAP_TESTS_TESTING_REAL_DATA_H_
