// Synthetic places for server tests: each "place" is a seeded seamless
// panorama (core/verification/testing/synthetic_panorama.h), encoded as PNG
// the way a robot sends it.
#ifndef LOOPMAP_SERVER_TESTING_TEST_IMAGES_H_
#define LOOPMAP_SERVER_TESTING_TEST_IMAGES_H_

#include <cstdint>
#include <string>
#include <vector>

#include "core/verification/testing/synthetic_panorama.h"
#include "opencv2/imgcodecs.hpp"

namespace loopmap::testing {

inline cv::Mat PlaceImage(uint32_t place, int width = 320, int height = 64) {
  return SyntheticPanorama(place * 7919u + 17u, width, height);
}

inline std::string EncodePng(const cv::Mat& image) {
  std::vector<uint8_t> bytes;
  cv::imencode(".png", image, bytes);
  return std::string(bytes.begin(), bytes.end());
}

}  // namespace loopmap::testing

#endif  // LOOPMAP_SERVER_TESTING_TEST_IMAGES_H_
