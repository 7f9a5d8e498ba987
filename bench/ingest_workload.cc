#include "bench/ingest_workload.h"

#include <cmath>
#include <cstring>
#include <numbers>
#include <random>

#include "server/testing/test_images.h"

namespace loopmap::bench {

const char* KindName(KeyframeKind kind) {
  return kind == KeyframeKind::kDescriptor ? "descriptor_1KiB" : "panorama_png_320x64";
}

bool ParseKind(const std::string& name, KeyframeKind* kind) {
  for (KeyframeKind k : {KeyframeKind::kDescriptor, KeyframeKind::kPanorama}) {
    if (name == KindName(k)) {
      *kind = k;
      return true;
    }
  }
  return false;
}

Workload::Workload(KeyframeKind kind) : kind_(kind) {
  if (kind_ == KeyframeKind::kDescriptor) {
    // Incompressible bytes, like a real descriptor.
    std::mt19937_64 rng(42);
    descriptor_.resize(kDescriptorBytes);
    for (char& c : descriptor_) c = static_cast<char>(rng());
    return;
  }
  for (int place = 0; place < kPlaces; ++place) {
    pngs_.push_back(testing::EncodePng(testing::PlaceImage(static_cast<uint32_t>(place))));
  }
}

void Workload::Fill(const std::string& map, int64_t seq, v1::Keyframe* keyframe,
                    const std::string& robot) const {
  keyframe->set_map(map);
  keyframe->set_robot_id(robot);
  keyframe->set_seq(seq);
  keyframe->set_stamp(0.1 * static_cast<double>(seq));
  v1::Pose2D* odometry = keyframe->mutable_odometry();
  if (kind_ == KeyframeKind::kDescriptor) {
    odometry->set_x(0.5 * static_cast<double>(seq));
    std::string* descriptor = keyframe->mutable_raw_descriptor();
    *descriptor = descriptor_;
    std::memcpy(descriptor->data(), &seq, sizeof(seq));  // Every row distinct.
    return;
  }
  // One lap is kPlaces metres; the heading at a place is the same on every
  // lap, so the same (robot-frame) panorama is what the robot sees there.
  const int place = static_cast<int>(seq % kPlaces);
  const double radius = kPlaces / (2.0 * std::numbers::pi);
  const double angle = 2.0 * std::numbers::pi * place / kPlaces;
  odometry->set_x(radius * std::sin(angle));
  odometry->set_y(radius * (1.0 - std::cos(angle)));
  odometry->set_theta(std::remainder(angle, 2.0 * std::numbers::pi));
  keyframe->set_image(pngs_[static_cast<size_t>(place)]);
  keyframe->set_panoramic(true);
}

double Workload::mean_image_bytes() const {
  if (pngs_.empty()) return 0.0;
  double total = 0.0;
  for (const std::string& png : pngs_) total += static_cast<double>(png.size());
  return total / static_cast<double>(pngs_.size());
}

}  // namespace loopmap::bench
