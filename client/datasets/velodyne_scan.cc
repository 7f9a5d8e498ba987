#include "client/datasets/velodyne_scan.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <numbers>
#include <system_error>

#include "absl/strings/str_cat.h"
#include "base/status_macros.h"

namespace loopmap {

absl::StatusOr<std::vector<VelodynePoint>> ParseVelodyneBin(const std::string& bytes,
                                                            const std::string& name) {
  static_assert(sizeof(VelodynePoint) == 16, "a KITTI record is 4 packed float32");
  if (bytes.size() % sizeof(VelodynePoint) != 0) {
    return absl::InvalidArgumentError(absl::StrCat(name, ": ", bytes.size(),
                                                   " bytes is not a multiple of 16 (x y z r "
                                                   "float32 per point); truncated?"));
  }
  std::vector<VelodynePoint> points(bytes.size() / sizeof(VelodynePoint));
  // The files are little-endian, as is every host loopmap builds on.
  std::memcpy(points.data(), bytes.data(), bytes.size());
  for (size_t i = 0; i < points.size(); ++i) {
    const VelodynePoint& p = points[i];
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z)) {
      return absl::InvalidArgumentError(
          absl::StrCat(name, ": point ", i, " has a non-finite coordinate"));
    }
  }
  return points;
}

absl::StatusOr<std::vector<VelodynePoint>> ReadVelodyneBin(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    return absl::NotFoundError(absl::StrCat("Velodyne scan ", path.string(), " not found"));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in.is_open()) {
    return absl::UnavailableError(absl::StrCat("cannot open Velodyne scan ", path.string()));
  }
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) {
    return absl::UnavailableError(absl::StrCat("reading Velodyne scan ", path.string(), " failed"));
  }
  return ParseVelodyneBin(bytes, path.string());
}

absl::Status PlanarScanOptions::Validate() const {
  if (!(std::isfinite(min_height_m) && std::isfinite(max_height_m) &&
        min_height_m < max_height_m)) {
    return absl::InvalidArgumentError(
        absl::StrCat("PlanarScanOptions heights must be finite with min < max, got [",
                     min_height_m, ", ", max_height_m, "]"));
  }
  if (!(std::isfinite(max_range_m) && min_range_m >= 0.0 && min_range_m < max_range_m)) {
    return absl::InvalidArgumentError(
        absl::StrCat("PlanarScanOptions ranges must satisfy 0 <= min < max (finite), got [",
                     min_range_m, ", ", max_range_m, ")"));
  }
  if (num_beams < 8 || num_beams > 100000) {
    return absl::InvalidArgumentError(
        absl::StrCat("PlanarScanOptions.num_beams must be in [8, 100000], got ", num_beams));
  }
  return absl::OkStatus();
}

absl::StatusOr<LaserScan> VelodyneToPlanarScan(absl::Span<const VelodynePoint> points,
                                               const PlanarScanOptions& options) {
  LM_RETURN_IF_ERROR(options.Validate());
  LaserScan scan;
  scan.angle_min = -std::numbers::pi;
  scan.angle_increment = 2.0 * std::numbers::pi / options.num_beams;
  scan.ranges.assign(options.num_beams, 0.f);
  for (const VelodynePoint& p : points) {
    if (p.z < options.min_height_m || p.z > options.max_height_m) continue;
    const double range = std::hypot(p.x, p.y);
    if (range < options.min_range_m || range >= options.max_range_m) continue;
    const double bearing = std::atan2(p.y, p.x);
    auto beam = static_cast<int>(std::lround((bearing - scan.angle_min) / scan.angle_increment));
    if (beam >= options.num_beams) beam -= options.num_beams;  // +pi is beam 0 (-pi).
    float& slot = scan.ranges[beam];
    if (slot == 0.f || range < slot) slot = static_cast<float>(range);
  }
  return scan;
}

}  // namespace loopmap
