#include "client/keyframe_log_source.h"

#include <fstream>
#include <iterator>

#include "absl/strings/str_format.h"
#include "base/status_macros.h"

namespace loopmap {
namespace {

absl::StatusOr<std::string> ReadBytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrFormat("cannot open %s", path.string()));
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

}  // namespace

absl::StatusOr<KeyframeLogSource> KeyframeLogSource::Open(const std::filesystem::path& dir,
                                                          std::string map, std::string robot_id,
                                                          bool panoramic) {
  LM_ASSIGN_OR_RETURN(std::vector<KeyframeLogRow> rows, ReadKeyframeLog(dir));
  return KeyframeLogSource(dir, std::move(map), std::move(robot_id), std::move(rows), panoramic);
}

absl::Status KeyframeLogSource::Fill(size_t i, v1::Keyframe* keyframe) const {
  const KeyframeLogRow& row = rows_[i];
  keyframe->set_map(map_);
  keyframe->set_robot_id(robot_id_);
  keyframe->set_seq(row.seq);
  keyframe->set_stamp(row.stamp);
  keyframe->mutable_odometry()->set_x(row.odom.x);
  keyframe->mutable_odometry()->set_y(row.odom.y);
  keyframe->mutable_odometry()->set_theta(row.odom.theta);
  if (!row.image_path.empty()) {
    LM_ASSIGN_OR_RETURN(*keyframe->mutable_image(), ReadBytes(dir_ / row.image_path));
    keyframe->set_panoramic(panoramic_);
  }
  if (!row.depth_path.empty()) {
    LM_ASSIGN_OR_RETURN(std::vector<float> depth, ReadDepthFile(dir_ / row.depth_path));
    keyframe->mutable_depth()->Assign(depth.begin(), depth.end());
  }
  if (!row.scan_path.empty()) {
    LM_ASSIGN_OR_RETURN(LaserScan scan, ReadScanFile(dir_ / row.scan_path));
    keyframe->mutable_scan()->set_angle_min(static_cast<float>(scan.angle_min));
    keyframe->mutable_scan()->set_angle_increment(static_cast<float>(scan.angle_increment));
    keyframe->mutable_scan()->mutable_ranges()->Assign(scan.ranges.begin(), scan.ranges.end());
  }
  return absl::OkStatus();
}

}  // namespace loopmap
