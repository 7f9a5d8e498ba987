// The keyframes ingest_bench streams, shared by its client process and its
// in-process stage measurements so both see byte-identical inputs.
//
//   kDescriptor: odometry along a straight line (0.5 m per keyframe) and a
//     1 KiB raw_descriptor, no image: the engine places the node and the store
//     persists it; no appearance work.
//   kPanorama: a 320x64 synthetic panorama (server/testing/test_images.h,
//     PNG-encoded once, before timing) on a 50 m circuit with one place per
//     metre, so from the second lap on every keyframe revisits a place: the
//     server decodes, extracts ORB features, signs (Haar), detects, verifies
//     and, on an accepted closure, relaxes the whole graph.
//
// Thread-safety: a Workload is immutable after construction; Fill() may be
// called from any thread.
#ifndef LOOPMAP_BENCH_INGEST_WORKLOAD_H_
#define LOOPMAP_BENCH_INGEST_WORKLOAD_H_

#include <cstdint>
#include <string>
#include <vector>

#include "loopmap/v1/map_service.pb.h"

namespace loopmap::bench {

enum class KeyframeKind { kDescriptor, kPanorama };

const char* KindName(KeyframeKind kind);
// False if `name` names no kind.
bool ParseKind(const std::string& name, KeyframeKind* kind);

class Workload {
 public:
  static constexpr size_t kDescriptorBytes = 1024;
  static constexpr int kPlaces = 50;  // Circuit length in metres, one place per metre.

  // Encodes the panoramas of a kPanorama workload (the slow part).
  explicit Workload(KeyframeKind kind);

  KeyframeKind kind() const { return kind_; }
  // Keyframe `seq` of `robot` in `map`.
  void Fill(const std::string& map, int64_t seq, v1::Keyframe* keyframe,
            const std::string& robot = "r0") const;
  // Mean encoded size of the panoramas; 0 for kDescriptor.
  double mean_image_bytes() const;

 private:
  KeyframeKind kind_;
  std::string descriptor_;         // kDescriptor: base payload, seq stamped in.
  std::vector<std::string> pngs_;  // kPanorama: one per place.
};

}  // namespace loopmap::bench

#endif  // LOOPMAP_BENCH_INGEST_WORKLOAD_H_
