// WallTexture: the procedurally generated paint on a simulated wall.
//
// A texture is a function of its seed only: the same seed always gives the
// same image, so a wall point looks identical from every viewpoint and in every
// run, and two walls sharing a texture id look identical (perceptual aliasing
// on purpose). The pattern is dense in corners and distinct colours at several
// scales (rectangles, blobs, stripe patches, small tiles) so that both ORB
// keypoints and coarse Haar-wavelet signatures have something to latch on to.
//
// Sampling is area-averaged through a mip pyramid, so a distant wall renders
// as a blurred version of a near one instead of aliasing.
//
// Thread-safety: immutable after construction; Sample() is safe from any
// number of threads.
#ifndef LOOPMAP_CLIENT_SIM_WALL_TEXTURE_H_
#define LOOPMAP_CLIENT_SIM_WALL_TEXTURE_H_

#include <cstdint>
#include <vector>

#include "absl/status/status.h"
#include "opencv2/core.hpp"

namespace loopmap::sim {

struct WallTextureOptions {
  // Physical size of one texture tile. Walls longer than width_m repeat the
  // tile, so keep walls shorter than this where repeats would matter.
  double width_m = 6.0;
  double height_m = 2.5;  // Matches the default wall height.
  // Finest resolution. 64 px/m is ~3x finer than a 320-column panorama sees
  // a wall 1.5 m away, so magnification blur is rare.
  double pixels_per_metre = 64.0;

  absl::Status Validate() const;
};

class WallTexture {
 public:
  // Requires options.Validate().ok().
  static WallTexture Generate(uint64_t seed, const WallTextureOptions& options = {});

  // Colour (BGR, 0..255) at (s_m along the wall, z_m above the floor),
  // averaged over a square footprint about `footprint_m` wide. s wraps every
  // width_m; z is clamped to [0, height_m].
  cv::Vec3f Sample(double s_m, double z_m, double footprint_m) const;

  // Average colour, e.g. to draw the wall on a map.
  cv::Scalar MeanColour() const { return mean_bgr_; }
  // The finest level, 8-bit BGR, for inspection and tests.
  const cv::Mat& image() const { return levels_.front(); }
  const WallTextureOptions& options() const { return options_; }

 private:
  WallTexture(WallTextureOptions options, std::vector<cv::Mat> levels);
  cv::Vec3f SampleLevel(int level, double u_px, double v_px) const;

  WallTextureOptions options_;
  std::vector<cv::Mat> levels_;  // levels_[k] is 2^-k of the finest, CV_8UC3.
  cv::Scalar mean_bgr_;
};

}  // namespace loopmap::sim

#endif  // LOOPMAP_CLIENT_SIM_WALL_TEXTURE_H_
