// Test and benchmark support: deterministic synthetic "scenes" standing in for
// camera images. Each seed gives a different arrangement of coloured shapes on
// a tinted background with sensor-like noise, so signatures of different seeds
// behave like signatures of different places. Header-only; not for production.
#ifndef LOOPMAP_CORE_APPEARANCE_TESTING_SYNTHETIC_SCENE_H_
#define LOOPMAP_CORE_APPEARANCE_TESTING_SYNTHETIC_SCENE_H_

#include <cstdint>

#include "opencv2/core.hpp"
#include "opencv2/imgproc.hpp"

namespace loopmap::testing {

inline cv::Scalar RandomColour(cv::RNG& rng) {
  return cv::Scalar(rng.uniform(0, 256), rng.uniform(0, 256), rng.uniform(0, 256));
}

// An 8-bit BGR image of `width` x `height`; identical for identical arguments.
inline cv::Mat MakeSyntheticScene(uint64_t seed, int width = 320, int height = 240) {
  cv::RNG rng(seed * 0x9E3779B97F4A7C15ull + 1);
  cv::Mat image(height, width, CV_8UC3, RandomColour(rng));
  // A floor/wall split at a random height, as in corridor images.
  const int horizon = rng.uniform(height / 4, 3 * height / 4);
  cv::rectangle(image, cv::Point(0, horizon), cv::Point(width, height), RandomColour(rng),
                cv::FILLED);
  const int shapes = rng.uniform(4, 12);
  for (int s = 0; s < shapes; ++s) {
    const cv::Point a(rng.uniform(0, width), rng.uniform(0, height));
    const cv::Point b(rng.uniform(0, width), rng.uniform(0, height));
    switch (rng.uniform(0, 3)) {
      case 0:
        cv::rectangle(image, a, b, RandomColour(rng), cv::FILLED);
        break;
      case 1:
        cv::circle(image, a, rng.uniform(5, height / 3), RandomColour(rng), cv::FILLED);
        break;
      default:
        cv::line(image, a, b, RandomColour(rng), rng.uniform(1, 8));
        break;
    }
  }
  cv::Mat noise(height, width, CV_16SC3);
  rng.fill(noise, cv::RNG::NORMAL, 0, 6);
  cv::Mat noisy;
  cv::add(image, noise, noisy, cv::noArray(), CV_8UC3);
  return noisy;
}

// `image` as a second visit might see it: brightness/contrast change, a small
// shift, and fresh noise. Deterministic in `seed`.
inline cv::Mat Revisit(const cv::Mat& image, uint64_t seed) {
  cv::RNG rng(seed * 0xD1B54A32D192ED03ull + 7);
  cv::Mat out;
  image.convertTo(out, CV_8UC3, rng.uniform(0.9, 1.1), rng.uniform(-10.0, 10.0));
  const cv::Mat shift =
      (cv::Mat_<double>(2, 3) << 1, 0, rng.uniform(-4, 5), 0, 1, rng.uniform(-4, 5));
  cv::warpAffine(out, out, shift, out.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  cv::Mat noise(out.size(), CV_16SC3);
  rng.fill(noise, cv::RNG::NORMAL, 0, 4);
  cv::add(out, noise, out, cv::noArray(), CV_8UC3);
  return out;
}

}  // namespace loopmap::testing

#endif  // LOOPMAP_CORE_APPEARANCE_TESTING_SYNTHETIC_SCENE_H_
