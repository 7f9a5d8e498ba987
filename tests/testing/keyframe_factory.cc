#include "tests/testing/keyframe_factory.h"

#include <cmath>
#include <numbers>

#include "server/testing/test_images.h"

namespace loopmap::testing {

std::string PlacePng(uint32_t place, int width, int height) {
  return EncodePng(PlaceImage(place, width, height));
}

KeyframeFactory::KeyframeFactory(KeyframeFactoryOptions options) : options_(std::move(options)) {
  if (options_.image_every > 0) {
    const int places = (options_.lap_keyframes + options_.image_every - 1) / options_.image_every;
    for (int p = 0; p < places; ++p) place_pngs_.push_back(PlacePng(static_cast<uint32_t>(p)));
  }
}

v1::Pose2D KeyframeFactory::Odometry(int64_t seq) const {
  // A circle of circumference lap_keyframes metres, starting at the origin
  // heading along +x, turning left.
  const double n = options_.lap_keyframes;
  const double radius = n / (2 * std::numbers::pi);
  const double a = 2 * std::numbers::pi * static_cast<double>(seq % options_.lap_keyframes) / n;
  v1::Pose2D pose;
  pose.set_x(radius * std::sin(a));
  pose.set_y(radius * (1 - std::cos(a)));
  pose.set_theta(std::remainder(a, 2 * std::numbers::pi));
  return pose;
}

bool KeyframeFactory::HasImage(int64_t seq) const {
  return options_.image_every > 0 && seq % options_.image_every == 0;
}

v1::Keyframe KeyframeFactory::Make(int64_t seq) const {
  v1::Keyframe keyframe;
  keyframe.set_map(options_.map);
  keyframe.set_robot_id(options_.robot_id);
  keyframe.set_seq(seq);
  keyframe.set_stamp(static_cast<double>(seq) * 0.5);
  *keyframe.mutable_odometry() = Odometry(seq);
  if (HasImage(seq)) {
    const size_t slot = static_cast<size_t>((seq % options_.lap_keyframes) / options_.image_every);
    keyframe.set_image(place_pngs_[slot]);
    keyframe.set_panoramic(true);
  } else {
    std::string descriptor(static_cast<size_t>(options_.raw_descriptor_bytes), '\0');
    uint64_t state = 0x9E3779B97F4A7C15ull * static_cast<uint64_t>(seq + 1);
    for (char& c : descriptor) {
      state ^= state << 13;
      state ^= state >> 7;
      state ^= state << 17;
      c = static_cast<char>(state & 0xFF);
    }
    keyframe.set_raw_descriptor(std::move(descriptor));
  }
  return keyframe;
}

}  // namespace loopmap::testing
