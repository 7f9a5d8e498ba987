// Synthetic textured panoramas for server tests: each "place" is a seeded
// pattern of coloured rectangles and circles, rich in corners, so Haar
// signatures and ORB features recognise a place and tell places apart.
#ifndef LOOPMAP_SERVER_TESTING_TEST_IMAGES_H_
#define LOOPMAP_SERVER_TESTING_TEST_IMAGES_H_

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "opencv2/core.hpp"
#include "opencv2/imgcodecs.hpp"
#include "opencv2/imgproc.hpp"

namespace loopmap::testing {

inline cv::Mat PlaceImage(uint32_t place, int width = 320, int height = 64) {
  std::mt19937 rng(place * 7919u + 17u);
  std::uniform_int_distribution<int> colour(0, 255);
  cv::Mat image(height, width, CV_8UC3,
                cv::Scalar(colour(rng), colour(rng), colour(rng)));
  for (int i = 0; i < 90; ++i) {
    const cv::Scalar c(colour(rng), colour(rng), colour(rng));
    const int x = std::uniform_int_distribution<int>(0, width - 1)(rng);
    const int y = std::uniform_int_distribution<int>(0, height - 1)(rng);
    const int w = std::uniform_int_distribution<int>(3, 30)(rng);
    const int h = std::uniform_int_distribution<int>(3, 25)(rng);
    if (i % 3 == 0) {
      cv::circle(image, {x, y}, w / 2 + 2, c, cv::FILLED);
    } else {
      cv::rectangle(image, {x, y}, {x + w, y + h}, c, cv::FILLED);
    }
  }
  return image;
}

// The place seen after turning so every column moves right by `shift`.
inline cv::Mat ShiftColumns(const cv::Mat& image, int shift) {
  cv::Mat out(image.size(), image.type());
  const int w = image.cols;
  shift = ((shift % w) + w) % w;
  for (int u = 0; u < w; ++u) image.col(u).copyTo(out.col((u + shift) % w));
  return out;
}

inline std::string EncodePng(const cv::Mat& image) {
  std::vector<uint8_t> bytes;
  cv::imencode(".png", image, bytes);
  return std::string(bytes.begin(), bytes.end());
}

}  // namespace loopmap::testing

#endif  // LOOPMAP_SERVER_TESTING_TEST_IMAGES_H_
