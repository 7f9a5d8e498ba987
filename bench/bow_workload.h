// Synthetic bags of words with the statistics of the real RTAB-Map samples
// (LOOPMAP_DATA/images/rtabmap-samples-lcd), for benchmarks at map sizes the
// real data does not reach. ORB features are extracted from the 84 images and
// quantized by a vocabulary grown from them; each synthetic node then takes a
// real bag size, and each of its words is, with the probability of a
// never-seen word, a fresh word, otherwise a copy of a uniformly chosen
// earlier occurrence (preferential attachment reproduces the real
// document-frequency tail). The fresh-word rate follows Heaps' law fitted on
// the real sequence, so the vocabulary keeps growing, ever more slowly.
// Without the data the process exits with an error naming LOOPMAP_DATA: a
// made-up workload would not measure what the benchmarks claim. Seeded, so
// runs compare.
#ifndef LOOPMAP_BENCH_BOW_WORKLOAD_H_
#define LOOPMAP_BENCH_BOW_WORKLOAD_H_

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/appearance/bow/bow_bag.h"
#include "core/appearance/bow/bow_vocabulary.h"

namespace loopmap {

// The sample images' folder, LOOPMAP_DATA/images/rtabmap-samples-lcd, or
// NOT_FOUND naming LOOPMAP_DATA and the missing path
// (tests/testing/real_data.h). A benchmark checks it before it starts.
absl::StatusOr<std::string> RtabmapImageDir();

// Heaps' law V(D) = k * D^beta for the vocabulary size after D descriptors,
// fitted on the real sequence's first and second halves.
struct RealStatistics {
  std::vector<int> bag_sizes;  // Descriptors per image.
  double heaps_k = 2.0;
  double heaps_beta = 0.8;
  double Vocabulary(double descriptors) const;
};

// Measured once per process (extracts ORB from the 84 images); exits with
// RtabmapImageDir's error when the images are absent.
const RealStatistics& Statistics();

class BagGenerator {
 public:
  explicit BagGenerator(uint32_t seed) : rng_(seed) {}
  // grow: a node added to the map (fresh words allowed); otherwise a query
  // (its never-seen words are dropped, as Quantize would).
  BowBag Next(bool grow);

 private:
  std::mt19937 rng_;
  std::vector<BowWordId> occurrences_;
  BowWordId next_word_ = 0;
  double descriptors_ = 0.0;
};

}  // namespace loopmap

#endif  // LOOPMAP_BENCH_BOW_WORKLOAD_H_
