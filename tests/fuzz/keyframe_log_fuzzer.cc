// libFuzzer target for the keyframe-log reader (client/keyframe_log.h): the
// bytes become `keyframes.csv` in a scratch directory and ReadKeyframeLog
// parses it.
//
// Invariants: never crashes; a refusal is INVALID_ARGUMENT (or NOT_FOUND /
// UNAVAILABLE for file problems); an accepted log has strictly increasing
// seqs, finite numbers and thetas in (-pi, pi], and WriteKeyframeLog writes it
// back so that it reads back identically (the header's round-trip promise).
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include "client/keyframe_log.h"

namespace {

void Check(bool condition) {
  if (!condition) std::abort();
}

const std::filesystem::path& ScratchDir() {
  static const std::filesystem::path* dir = [] {
    std::string pattern = (std::filesystem::temp_directory_path() / "keyframe-log-fuzz-XXXXXX");
    Check(mkdtemp(pattern.data()) != nullptr);
    return new std::filesystem::path(pattern);
  }();
  return *dir;
}

bool ThetaOk(double theta) {
  return std::isfinite(theta) && theta > -std::numbers::pi && theta <= std::numbers::pi;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::filesystem::path in_dir = ScratchDir() / "in";
  const std::filesystem::path out_dir = ScratchDir() / "out";
  std::filesystem::create_directories(in_dir);
  {
    std::ofstream out(in_dir / loopmap::kKeyframeLogFileName, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  absl::StatusOr<std::vector<loopmap::KeyframeLogRow>> rows = loopmap::ReadKeyframeLog(in_dir);
  if (!rows.ok()) {
    Check(rows.status().code() == absl::StatusCode::kInvalidArgument);
    return 0;
  }
  for (size_t i = 0; i < rows->size(); ++i) {
    const loopmap::KeyframeLogRow& row = (*rows)[i];
    if (i > 0) Check(row.seq > (*rows)[i - 1].seq);
    Check(std::isfinite(row.stamp) && std::isfinite(row.odom.x) && std::isfinite(row.odom.y));
    Check(ThetaOk(row.odom.theta));
    if (row.ground_truth) {
      Check(std::isfinite(row.ground_truth->x) && std::isfinite(row.ground_truth->y));
      Check(ThetaOk(row.ground_truth->theta));
    }
  }
  Check(loopmap::WriteKeyframeLog(out_dir, *rows).ok());
  absl::StatusOr<std::vector<loopmap::KeyframeLogRow>> again = loopmap::ReadKeyframeLog(out_dir);
  Check(again.ok());
  Check(*again == *rows);
  return 0;
}
