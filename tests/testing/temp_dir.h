// Test environment: a scratch directory removed with its owner, and the paths
// of the binaries under test.
//
// Thread-safety: TempDir is not shared between threads; the free functions
// are reentrant.
#ifndef LOOPMAP_TESTS_TESTING_TEMP_DIR_H_
#define LOOPMAP_TESTS_TESTING_TEMP_DIR_H_

#include <filesystem>
#include <string>

namespace loopmap::testing {

// A fresh directory under $TMPDIR (or /tmp), named after `prefix`, removed
// recursively on destruction.
class TempDir {
 public:
  explicit TempDir(const std::string& prefix = "loopmap-test");
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

// $LOOPMAP_BIN_DIR/<name> (loopmap_test() means to set it to <build>/bin),
// else <build>/bin/<name> as configured.
std::filesystem::path BinaryPath(const std::string& name);

// Whole file as bytes; empty if it cannot be read.
std::string ReadFileOrEmpty(const std::filesystem::path& path);

}  // namespace loopmap::testing

#endif  // LOOPMAP_TESTS_TESTING_TEMP_DIR_H_
