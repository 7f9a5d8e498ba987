#include "client/datasets/carmen_keyframe_log.h"

#include <system_error>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "base/status_macros.h"
#include "client/keyframe_log.h"

namespace loopmap {

absl::Status WriteCarmenKeyframeLog(const CarmenLog& log, const std::vector<size_t>& keyframes,
                                    const std::filesystem::path& dir) {
  for (size_t k = 0; k < keyframes.size(); ++k) {
    if (keyframes[k] >= log.scans.size() || (k > 0 && keyframes[k] <= keyframes[k - 1])) {
      return absl::InvalidArgumentError(absl::StrCat("keyframe ", k, " names scan ", keyframes[k],
                                                     ": indices must increase and be < ",
                                                     log.scans.size()));
    }
  }
  std::error_code ec;
  std::filesystem::create_directories(dir / "scans", ec);
  if (ec) {
    return absl::UnavailableError(
        absl::StrCat("cannot create ", (dir / "scans").string(), ": ", ec.message()));
  }
  std::vector<KeyframeLogRow> rows;
  rows.reserve(keyframes.size());
  for (size_t k = 0; k < keyframes.size(); ++k) {
    const CarmenScan& scan = log.scans[keyframes[k]];
    KeyframeLogRow row;
    row.seq = static_cast<int64_t>(k);
    row.stamp = scan.stamp;
    row.odom = scan.T_odom_robot;
    row.scan_path = absl::StrFormat("scans/%06d.scan", k);
    row.ground_truth = scan.T_world_robot;
    LM_RETURN_IF_ERROR(WriteScanFile(dir / row.scan_path, scan.scan));
    rows.push_back(std::move(row));
  }
  return WriteKeyframeLog(dir, rows);
}

}  // namespace loopmap
