// ReadCarmenLog: the 2-D laser logs of the Radish / Freiburg "corrected" CARMEN
// datasets (LOOPMAP_DATA/laser/carmen/*.log.gz), one value per front-laser scan.
//
// Lines used (one message per line; '#' comments, PARAM, SYNC, NEFF, RLASER,
// TRUEPOS and unknown messages are skipped):
//     ODOM x y theta tv rv accel timestamp host logger_timestamp
//     FLASER n r_1 .. r_n x y theta odom_x odom_y odom_theta timestamp host logger_timestamp
// In the *corrected* logs FLASER's x y theta (and its odom_* copy) are the
// scan-matching-corrected poses: they are the ground truth T_world_robot here.
// The odometry of a scan is T_odom_robot from the ODOM messages, linearly
// interpolated at the scan's timestamp (heading along the shorter arc). ODOM
// timestamps are not monotonic in these files (intel: 1498 steps back), so the
// messages are stably sorted by timestamp first; a scan outside the ODOM time
// span takes the nearest ODOM pose.
// Some public logs were written with too few digits in their stamps: runs of
// scans then carry the same stamp, and interpolating by stamp gives them all
// one pose (a replay then sees the robot stand still). A laser takes no two
// scans at the same instant, so when two FLASER messages share a stamp the
// stamps cannot order the messages, and each scan instead takes the pose of
// the last ODOM message before it in the file (the first one, for scans
// before any); CarmenLog::warning says so. Note (measured): in these corrected logs
// ODOM stays within ~0.2 m / 0.15 rad of the corrected pose, i.e. it is not the
// robot's drifting raw odometry, whatever its name says.
//
// Beams span 180 degrees counter-clockwise from -90 degrees (robot frame; the
// logs' robot_frontlaser_offset is 0): angle_increment = pi / (n - n % 2), so
// n = 180 or 181 gives 1 degree and 360 or 361 gives 0.5 degree. Readings at or
// beyond options.max_valid_range_m (the 81.83 / 81.91 "max range" markers) and
// non-positive readings become 0, the keyframe-log "no return".
//
// Input may be plain text or gzip (zlib reads both). Errors: NOT_FOUND for a
// missing file, UNAVAILABLE for read failures, INVALID_ARGUMENT naming the file
// and 1-based line for a malformed message, for a log with no FLASER message,
// and for one with no ODOM message (naming the first scan's line).
//
// Thread-safety: reentrant.
#ifndef LOOPMAP_CLIENT_DATASETS_CARMEN_READER_H_
#define LOOPMAP_CLIENT_DATASETS_CARMEN_READER_H_

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "client/keyframe_log.h"
#include "core/types.h"

namespace loopmap {

struct CarmenReaderOptions {
  // Default 40 m. Readings >= this are "no return" (set to 0). The SICK
  // scanners of these logs report 81.83 / 81.91 m for no echo and have a
  // usable range of ~50 m at best; lower it to drop long, noisy readings.
  double max_valid_range_m = 40.0;

  // INVALID_ARGUMENT unless max_valid_range_m is finite and > 0.
  absl::Status Validate() const;
};

struct CarmenScan {
  int64_t line = 0;     // 1-based line of the FLASER message in the file.
  double stamp = 0.0;   // The message's timestamp field, seconds.
  LaserScan scan;       // Robot frame, see the header comment.
  Pose2 T_odom_robot;   // ODOM interpolated at `stamp`.
  Pose2 T_world_robot;  // The corrected pose (ground truth).
};

// How the scans got their odometry (see the header comment).
enum class CarmenOdometryPairing { kInterpolatedByStamp, kLastBeforeInFile };

struct CarmenLog {
  std::vector<CarmenScan> scans;  // In file order.
  int64_t odom_messages = 0;
  CarmenOdometryPairing pairing = CarmenOdometryPairing::kInterpolatedByStamp;
  // Empty, or why the odometry was not interpolated by stamp: callers show it
  // to the user.
  std::string warning;
};

absl::StatusOr<CarmenLog> ReadCarmenLog(const std::filesystem::path& path,
                                        const CarmenReaderOptions& options = {});

// Parses a whole log held in memory; `name` stands for the file in messages.
absl::StatusOr<CarmenLog> ParseCarmenLog(const std::string& text, const std::string& name,
                                         const CarmenReaderOptions& options = {});

}  // namespace loopmap

#endif  // LOOPMAP_CLIENT_DATASETS_CARMEN_READER_H_
