#include "client/sim/renderer.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "core/panorama.h"

namespace loopmap::sim {
namespace {

// Below this |cos| a wall is so oblique that one column spans metres of it;
// the clamp caps the mip level rather than averaging the whole texture.
constexpr double kMinCosIncidence = 0.1;

}  // namespace

absl::Status RenderOptions::Validate() const {
  if (width < 8 || height < 2 || width > 16384 || height > 4096) {
    return absl::InvalidArgumentError(
        "RenderOptions: width must be in [8, 16384] and height in [2, 4096]");
  }
  if (!(vertical_fov_rad > 0.0 && vertical_fov_rad < 0.95 * std::numbers::pi)) {
    return absl::InvalidArgumentError("RenderOptions: vertical_fov_rad must be in (0, 0.95*pi)");
  }
  if (!(camera_height_m > 0.0) || !(max_range_m > 0.0)) {
    return absl::InvalidArgumentError(
        "RenderOptions: camera_height_m and max_range_m must be positive");
  }
  return absl::OkStatus();
}

Panorama RenderPanorama(const World& world, const Pose2& T_world_robot,
                        const RenderOptions& options) {
  if (absl::Status status = options.Validate(); !status.ok()) {
    std::fprintf(stderr, "RenderPanorama: %s\n", std::string(status.message()).c_str());
    std::abort();
  }
  const int w = options.width, h = options.height;
  Panorama out;
  out.image.create(h, w, CV_8UC3);
  out.depth.assign(w, 0.0f);

  // Per-row elevation terms, shared by every column.
  const double row_step = options.vertical_fov_rad / h;
  std::vector<double> tan_elev(h), footprint_per_metre_v(h);
  for (int v = 0; v < h; ++v) {
    const double e = options.vertical_fov_rad / 2.0 - row_step * (v + 0.5);
    tan_elev[v] = std::tan(e);
    // d/de (d tan e) = d / cos^2 e: the wall height one row covers per metre of range.
    footprint_per_metre_v[v] = row_step * (1.0 + tan_elev[v] * tan_elev[v]);
  }
  const double column_step = 2.0 * std::numbers::pi / w;
  const Point2 origin{T_world_robot.x, T_world_robot.y};
  const double wall_height = world.wall_height_m();

  for (int u = 0; u < w; ++u) {
    const double angle = T_world_robot.theta + PanoramaBearing(u, w);
    const std::optional<RayHit> hit = world.Raycast(origin, angle, options.max_range_m);
    const WallTexture* texture = nullptr;
    double footprint_h = 0.0;
    if (hit) {
      out.depth[u] = static_cast<float>(hit->distance_m);
      texture = &world.texture(world.walls()[hit->wall_index].texture_id);
      footprint_h = hit->distance_m * column_step / std::max(hit->cos_incidence, kMinCosIncidence);
    }
    for (int v = 0; v < h; ++v) {
      cv::Vec3b& pixel = out.image.at<cv::Vec3b>(v, u);
      const bool looks_up = tan_elev[v] > 0.0;
      if (!hit) {
        pixel = looks_up ? options.sky_bgr : options.floor_bgr;
        continue;
      }
      const double z = options.camera_height_m + hit->distance_m * tan_elev[v];
      if (z < 0.0) {
        pixel = options.floor_bgr;
      } else if (z > wall_height) {
        pixel = options.sky_bgr;
      } else {
        const double footprint = std::max(footprint_h, hit->distance_m * footprint_per_metre_v[v]);
        const cv::Vec3f c = texture->Sample(hit->s_m, z, footprint);
        pixel = cv::Vec3b(cv::saturate_cast<uchar>(c[0]), cv::saturate_cast<uchar>(c[1]),
                          cv::saturate_cast<uchar>(c[2]));
      }
    }
  }
  return out;
}

}  // namespace loopmap::sim
