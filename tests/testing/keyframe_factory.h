// Synthetic wire keyframes for integration tests: a robot driving laps of a
// circle with exact odometry, sending mostly descriptor-only keyframes (a
// 1 KiB raw_descriptor) and, every few keyframes, a PNG panorama of one of a
// few places, so revisits can close loops.
//
// Deterministic in its options. Thread-safety: const methods are safe to call
// concurrently.
#ifndef LOOPMAP_TESTS_TESTING_KEYFRAME_FACTORY_H_
#define LOOPMAP_TESTS_TESTING_KEYFRAME_FACTORY_H_

#include <cstdint>
#include <string>
#include <vector>

#include "loopmap/v1/map_service.pb.h"

namespace loopmap::testing {

struct KeyframeFactoryOptions {
  std::string map;
  std::string robot_id = "robot-1";
  // Keyframes per lap of the circle, one metre apart.
  int lap_keyframes = 40;
  // Every image_every-th keyframe carries a panorama (0 = none); the place
  // shown depends on the position in the lap, so each lap sees the same ones.
  int image_every = 10;
  int raw_descriptor_bytes = 1024;
};

class KeyframeFactory {
 public:
  explicit KeyframeFactory(KeyframeFactoryOptions options);

  // The keyframe with sequence number `seq` (>= 0).
  v1::Keyframe Make(int64_t seq) const;
  // The exact odometry pose of `seq`.
  v1::Pose2D Odometry(int64_t seq) const;
  bool HasImage(int64_t seq) const;
  const KeyframeFactoryOptions& options() const { return options_; }

 private:
  KeyframeFactoryOptions options_;
  std::vector<std::string> place_pngs_;  // One per image slot in a lap.
};

// A PNG of the synthetic panorama of `place` (server/testing/test_images.h).
std::string PlacePng(uint32_t place, int width = 320, int height = 64);

}  // namespace loopmap::testing

#endif  // LOOPMAP_TESTS_TESTING_KEYFRAME_FACTORY_H_
