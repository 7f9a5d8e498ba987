// Velodyne point clouds (KITTI's velodyne/NNNNNN.bin) and their reduction to
// one planar 2-D laser scan, so the Scan Context + PLICP laser pipeline
// (core/appearance/laser, core/verification/laser) can run on a 3-D LiDAR.
//
// File format: consecutive little-endian float32 records (x, y, z,
// reflectance), 16 bytes per point, in the sensor frame: x forward, y left,
// z up, metres (the HDL-64E of KITTI, mounted 1.73 m above the road).
//
// Planar scan: of the points whose height z lies in [min_height_m,
// max_height_m] (relative to the sensor) and whose horizontal range
// hypot(x, y) lies in [min_range_m, max_range_m), beam i (bearing
// -pi + i * 2 pi / num_beams, counter-clockwise) keeps the nearest range among
// the points whose bearing atan2(y, x) rounds to it; a beam with none reads 0
// ("no return"). The height band drops the road (at z ~ -1.73 m) and the tree
// tops, leaving what a 2-D scanner at roof height would see: walls, parked
// cars, trunks and poles. Nearest-per-beam is what a single-echo 2-D scanner
// reports, and it keeps the scan's beam order for PLICP's neighbour segments.
//
// Errors: NOT_FOUND for a missing file, UNAVAILABLE for read failures,
// INVALID_ARGUMENT for a size that is not a multiple of 16 bytes or a
// non-finite coordinate (naming the point), and for invalid options.
//
// Thread-safety: reentrant; pure functions over values.
#ifndef LOOPMAP_CLIENT_DATASETS_VELODYNE_SCAN_H_
#define LOOPMAP_CLIENT_DATASETS_VELODYNE_SCAN_H_

#include <filesystem>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "client/keyframe_log.h"

namespace loopmap {

struct VelodynePoint {
  float x = 0.f;
  float y = 0.f;
  float z = 0.f;
  float reflectance = 0.f;
};

absl::StatusOr<std::vector<VelodynePoint>> ReadVelodyneBin(const std::filesystem::path& path);
// Decodes the bytes of a .bin file; `name` stands for the file in messages.
absl::StatusOr<std::vector<VelodynePoint>> ParseVelodyneBin(const std::string& bytes,
                                                            const std::string& name);

struct PlanarScanOptions {
  // Defaults -1.0 m / +1.0 m around the sensor (0.73-2.73 m above the road):
  // above kerbs and low vegetation, through car bodies and building walls.
  // A narrower band keeps fewer beams; a wider one lets the road in on slopes.
  double min_height_m = -1.0;
  double max_height_m = 1.0;
  // Default 3 m: returns from the recording car itself (roof, mirrors) lie
  // within ~2.5 m of the sensor.
  double min_range_m = 3.0;
  // Default 80 m, about the HDL-64E's useful range on cars and walls.
  double max_range_m = 80.0;
  // Default 720 beams (0.5 degree). At 40 m adjacent beams are 0.35 m apart,
  // under PLICP's 1 m segment limit; the HDL-64E samples ~0.09 degree, so
  // most beams of a structured scene have a return.
  int num_beams = 720;

  // INVALID_ARGUMENT unless the heights are finite with min < max, 0 <=
  // min_range_m < max_range_m (finite), and 8 <= num_beams <= 100000.
  absl::Status Validate() const;
};

// The planar scan of a cloud, see above. INVALID_ARGUMENT for invalid options.
absl::StatusOr<LaserScan> VelodyneToPlanarScan(absl::Span<const VelodynePoint> points,
                                               const PlanarScanOptions& options = {});

}  // namespace loopmap

#endif  // LOOPMAP_CLIENT_DATASETS_VELODYNE_SCAN_H_
