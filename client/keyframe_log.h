// The robot-side keyframe log: what a robot (or the simulator) records and the
// offline tools replay into a map.
//
// A log is a directory holding `keyframes.csv`, one row per keyframe, with the
// exact header
//     seq,stamp,odom_x,odom_y,odom_theta,image,depth,scan,gt_x,gt_y,gt_theta
// `odom_*` is the raw odometry pose T_odom_robot (core/types.h conventions);
// `image`, `depth` and `scan` are paths relative to the directory and may be
// empty; `gt_*` is the ground-truth pose T_world_robot and is either all empty
// or all present. There is no quoting: a path may not contain ',', '\r' or
// '\n', and may not be absolute.
//
// Depth files (one per panorama): a single text line of W space-separated
// floats, the range in metres seen by each panorama column (core/panorama.h);
// a value <= 0 means "no return".
//
// Scan files (2-D laser): a single text line
//     angle_min angle_increment r0 r1 ...
// angles in radians relative to the robot heading, counter-clockwise; a range
// <= 0 means "no return".
//
// Guarantees: a successful Read returns rows in file order with seq strictly
// increasing, every number finite and every odometry/ground-truth theta wrapped
// to (-pi, pi]. Write rejects what Read would reject, so anything written reads
// back identically (doubles are printed in shortest round-trip form). Errors
// are INVALID_ARGUMENT naming the file, line and field; NOT_FOUND when a file
// is missing; UNAVAILABLE for I/O failures.
//
// Thread-safety: the functions are reentrant; concurrent writes to the same
// directory are not coordinated.
#ifndef LOOPMAP_CLIENT_KEYFRAME_LOG_H_
#define LOOPMAP_CLIENT_KEYFRAME_LOG_H_

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/types.h"

namespace loopmap {

// The file inside a log directory that lists the keyframes.
inline constexpr char kKeyframeLogFileName[] = "keyframes.csv";
inline constexpr char kKeyframeLogHeader[] =
    "seq,stamp,odom_x,odom_y,odom_theta,image,depth,scan,gt_x,gt_y,gt_theta";

struct KeyframeLogRow {
  int64_t seq = 0;
  double stamp = 0.0;  // Seconds; any epoch, but one per log.
  Pose2 odom;          // T_odom_robot, raw odometry.
  // Relative to the log directory exactly as written in the file; empty when
  // the keyframe has no such measurement.
  std::string image_path;
  std::string depth_path;
  std::string scan_path;
  std::optional<Pose2> ground_truth;  // T_world_robot, when known.

  friend bool operator==(const KeyframeLogRow&, const KeyframeLogRow&) = default;
};

// Reads `dir`/keyframes.csv. Blank lines are ignored; a trailing '\r' on a line
// is tolerated.
absl::StatusOr<std::vector<KeyframeLogRow>> ReadKeyframeLog(const std::filesystem::path& dir);

// Writes `dir`/keyframes.csv (creating `dir` if needed) through a temporary
// file renamed into place, so a reader never sees half a log. Referenced
// image/depth/scan files are not checked: the caller writes them.
absl::Status WriteKeyframeLog(const std::filesystem::path& dir,
                              const std::vector<KeyframeLogRow>& rows);

// Depth file: ranges per panorama column, metres.
absl::StatusOr<std::vector<float>> ReadDepthFile(const std::filesystem::path& path);
absl::Status WriteDepthFile(const std::filesystem::path& path, const std::vector<float>& depth);

struct LaserScan {
  double angle_min = 0.0;        // Bearing of ranges[0], radians.
  double angle_increment = 0.0;  // Bearing step between ranges, radians, != 0.
  std::vector<float> ranges;     // Metres; <= 0 means no return.

  friend bool operator==(const LaserScan&, const LaserScan&) = default;
};

absl::StatusOr<LaserScan> ReadScanFile(const std::filesystem::path& path);
absl::Status WriteScanFile(const std::filesystem::path& path, const LaserScan& scan);

}  // namespace loopmap

#endif  // LOOPMAP_CLIENT_KEYFRAME_LOG_H_
