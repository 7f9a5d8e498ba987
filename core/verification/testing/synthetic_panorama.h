// Test-only: seeded synthetic 360-degree panoramas. Shapes are drawn three
// times (at x - W, x, x + W) so the texture is seamless across the left/right
// edge, as a real panorama is; a circular column shift is then exactly a pure
// heading change (core/panorama.h).
#ifndef LOOPMAP_CORE_VERIFICATION_TESTING_SYNTHETIC_PANORAMA_H_
#define LOOPMAP_CORE_VERIFICATION_TESTING_SYNTHETIC_PANORAMA_H_

#include <cstdint>

#include "opencv2/core.hpp"
#include "opencv2/imgproc.hpp"

namespace loopmap::testing {

// `shapes` random filled rectangles and circles in random colours.
inline cv::Mat SyntheticPanorama(uint64_t seed, int width = 320, int height = 64,
                                 int shapes = 150) {
  cv::RNG rng(seed);
  cv::Mat image(height, width, CV_8UC3,
                cv::Scalar(rng.uniform(0, 256), rng.uniform(0, 256), rng.uniform(0, 256)));
  for (int s = 0; s < shapes; ++s) {
    const cv::Scalar colour(rng.uniform(0, 256), rng.uniform(0, 256), rng.uniform(0, 256));
    const int x = rng.uniform(0, width), y = rng.uniform(-4, height + 4);
    const bool circle = rng.uniform(0, 3) == 0;
    const int a = rng.uniform(2, 16), b = rng.uniform(2, 16);
    for (int offset : {-width, 0, width}) {
      if (circle) {
        cv::circle(image, {x + offset, y}, a, colour, cv::FILLED, cv::LINE_8);
      } else {
        cv::rectangle(image, cv::Rect(x + offset, y, a, b), colour, cv::FILLED, cv::LINE_8);
      }
    }
  }
  return image;
}

// Circular shift of the columns by k: column u moves to (u + k) mod W, as when
// the robot turns left by k * 2 pi / W.
inline cv::Mat ShiftColumns(const cv::Mat& image, int k) {
  const int width = image.cols;
  const int shift = ((k % width) + width) % width;
  cv::Mat out(image.size(), image.type());
  for (int u = 0; u < width; ++u) image.col(u).copyTo(out.col((u + shift) % width));
  return out;
}

// Adds seeded Gaussian pixel noise (sigma in grey levels) and a brightness
// offset, so matches are not bit-exact.
inline cv::Mat AddNoise(const cv::Mat& image, uint64_t seed, double sigma, double brightness) {
  cv::RNG rng(seed);
  cv::Mat noise(image.size(), CV_16SC3);
  rng.fill(noise, cv::RNG::NORMAL, cv::Scalar::all(brightness), cv::Scalar::all(sigma));
  cv::Mat out;
  cv::Mat wide;
  image.convertTo(wide, CV_16SC3);
  wide += noise;
  wide.convertTo(out, CV_8UC3);
  return out;
}

}  // namespace loopmap::testing

#endif  // LOOPMAP_CORE_VERIFICATION_TESTING_SYNTHETIC_PANORAMA_H_
