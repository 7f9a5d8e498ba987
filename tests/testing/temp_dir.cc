#include "tests/testing/temp_dir.h"

#include <stdlib.h>

#include <cstdlib>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <system_error>

namespace loopmap::testing {

TempDir::TempDir(const std::string& prefix) {
  const char* tmp = std::getenv("TMPDIR");
  std::string pattern =
      std::string(tmp != nullptr && *tmp != '\0' ? tmp : "/tmp") + "/" + prefix + "-XXXXXX";
  if (mkdtemp(pattern.data()) == nullptr) {
    throw std::runtime_error("mkdtemp failed for " + pattern);
  }
  path_ = pattern;
}

TempDir::~TempDir() {
  std::error_code ignored;
  std::filesystem::remove_all(path_, ignored);
}

std::filesystem::path BinaryPath(const std::string& name) {
  const char* dir = std::getenv("LOOPMAP_BIN_DIR");
  if (dir != nullptr && *dir != '\0') return std::filesystem::path(dir) / name;
#ifdef LOOPMAP_TEST_BIN_DIR
  // The build's own bin directory: loopmap_test()'s ENVIRONMENT does not reach
  // the tests gtest_discover_tests() registers (its list is split into
  // separate properties), and a test run by hand has no environment either.
  return std::filesystem::path(LOOPMAP_TEST_BIN_DIR) / name;
#else
  return {};
#endif
}

std::string ReadFileOrEmpty(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {};
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

}  // namespace loopmap::testing
