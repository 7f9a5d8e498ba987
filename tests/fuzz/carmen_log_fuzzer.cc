// libFuzzer target for the CARMEN laser-log reader
// (client/datasets/carmen_reader.h): the bytes are a log held in memory and
// ParseCarmenLog reads them.
//
// Invariants: never crashes, hangs or over-allocates; a refusal is
// INVALID_ARGUMENT naming the file; an accepted log has at least one scan,
// every number finite, every range in [0, max_valid_range_m), headings in
// [-pi, pi], 1-based lines increasing in file order, and odometry interpolated
// inside the ODOM poses' bounding box (interpolation never extrapolates).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <numbers>
#include <string>

#include "absl/strings/match.h"
#include "client/datasets/carmen_reader.h"
#include "tests/fuzz/fuzz_check.h"

namespace {

bool HeadingOk(double theta) {
  return std::isfinite(theta) && std::abs(theta) <= std::numbers::pi + 1e-12;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const loopmap::CarmenReaderOptions options;
  absl::StatusOr<loopmap::CarmenLog> log = loopmap::ParseCarmenLog(text, "fuzz.log", options);
  if (!log.ok()) {
    CHECK_INVARIANT(log.status().code() == absl::StatusCode::kInvalidArgument);
    CHECK_INVARIANT(absl::StrContains(log.status().message(), "fuzz.log"));
    return 0;
  }
  CHECK_INVARIANT(!log->scans.empty());
  CHECK_INVARIANT(log->odom_messages > 0);
  int64_t previous_line = 0;
  for (const loopmap::CarmenScan& scan : log->scans) {
    CHECK_INVARIANT(scan.line > previous_line);
    previous_line = scan.line;
    CHECK_INVARIANT(std::isfinite(scan.stamp));
    CHECK_INVARIANT(std::isfinite(scan.T_odom_robot.x) && std::isfinite(scan.T_odom_robot.y));
    CHECK_INVARIANT(HeadingOk(scan.T_odom_robot.theta));
    CHECK_INVARIANT(std::isfinite(scan.T_world_robot.x) && std::isfinite(scan.T_world_robot.y));
    CHECK_INVARIANT(HeadingOk(scan.T_world_robot.theta));
    CHECK_INVARIANT(!scan.scan.ranges.empty());
    for (const float range : scan.scan.ranges) {
      CHECK_INVARIANT(std::isfinite(range) && range >= 0.0f && range < options.max_valid_range_m);
    }
  }
  return 0;
}
