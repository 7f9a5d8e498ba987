// WriteCarmenKeyframeLog: turns a CARMEN log into the project's keyframe log
// (client/keyframe_log.h), so `loopmap replay DIR` streams a real laser log
// into a map as a robot would.
//
// For each selected scan i (in the given order) it writes `scans/<seq>.scan`
// (WriteScanFile) and one keyframes.csv row: seq = position in `keyframes`,
// stamp, odom = T_odom_robot, scan = the relative path, ground truth =
// T_world_robot (the corrected pose). Images and depth are empty.
//
// Errors: INVALID_ARGUMENT for an index out of range or non-increasing
// indices; otherwise those of WriteScanFile / WriteKeyframeLog. keyframes.csv is
// written last, so a failure never leaves a log that names missing scans.
//
// Thread-safety: reentrant; concurrent writes to one directory are not
// coordinated.
#ifndef LOOPMAP_CLIENT_DATASETS_CARMEN_KEYFRAME_LOG_H_
#define LOOPMAP_CLIENT_DATASETS_CARMEN_KEYFRAME_LOG_H_

#include <cstddef>
#include <filesystem>
#include <vector>

#include "absl/status/status.h"
#include "client/datasets/carmen_reader.h"

namespace loopmap {

absl::Status WriteCarmenKeyframeLog(const CarmenLog& log, const std::vector<size_t>& keyframes,
                                    const std::filesystem::path& dir);

}  // namespace loopmap

#endif  // LOOPMAP_CLIENT_DATASETS_CARMEN_KEYFRAME_LOG_H_
