// BowVocabulary: a binary (ORB, 256-bit) visual vocabulary that grows from the
// map's own keyframes, so no pre-trained vocabulary is needed
// (ALGORITHMS.md 1; issue 3 item 1).
//
// Words are leaders: the first descriptor seen that was farther than
// `radius_bits` (Hamming) from every existing word becomes a new word, and
// keeps its bits forever (words never move, so a node's bag never goes stale).
// Two lookups (BowLookup): cells, approximate and bounded (below, the
// default), or exact nearest-word-within-radius by multi-index hashing: the
// 256 bits are cut into 16 chunks of 16 bits; by the pigeonhole principle a
// word within r bits agrees with the descriptor to within floor(r / 16) bits
// on at least one chunk, so probing every chunk's table with all flips of up
// to floor(r / 16) bits finds every word within r, and the nearest (ties: the
// lowest word id) is returned.
//
// Guarantees: deterministic for identical descriptor sequences (rows are
// processed in order, and a word created by an earlier row of the same image
// can absorb a later one). The vocabulary saturates on repeated images: with
// the exact lookup a descriptor identical to an existing word never creates
// one; with the cell lookup (BowLookup::kCells, the default) almost never
// (only if its word sits in a cell it does not probe).
//
// Costs, cells: ~72 bytes per word; a lookup computes one distance per
// centre (1024) and one per word of the 4 probed cells. Exact: ~4 MB fixed
// (16 tables of 65536 list heads) plus ~96 bytes per word. A lookup probes 16 * (1 + 16 [+ 120])
// buckets for r < 32 [r < 48], but stops after the exact-chunk probes when they found a word within
// 15 bits (then provably the nearest), which is the common case for a revisit.
//
// Thread-safety: const methods are safe concurrently; Grow needs exclusive
// access (single writer, as for HaarIndex).
#ifndef LOOPMAP_CORE_APPEARANCE_BOW_BOW_VOCABULARY_H_
#define LOOPMAP_CORE_APPEARANCE_BOW_BOW_VOCABULARY_H_

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "opencv2/core/mat.hpp"

namespace loopmap {

using BowWordId = uint32_t;
inline constexpr BowWordId kNoBowWord = 0xFFFFFFFFu;

enum class BowLookup : uint8_t {
  // Multi-index hashing (below): exact, but the buckets fill as the
  // vocabulary grows, and a lookup probes 272 of them, so an image's lookup
  // slows with the vocabulary (bench/camera_detection_bench times it at
  // growing sizes, beside kCells).
  kExact = 1,
  // Words grouped in cells around the first `cells` words (which, taken in
  // arrival order, follow the descriptors' density); a lookup scans the
  // `probe_cells` cells with the nearest centres, so its cost is bounded by
  // cells + probe_cells * words / cells distances over contiguous memory.
  // Approximate: a word in a cell not probed is missed, and the descriptor
  // may become a duplicate word.
  kCells = 2,
};

struct BowVocabularyOptions {
  // Default 31. A descriptor farther than this from every word becomes a new
  // word. Smaller radii give more, finer words (more distinctive, slower
  // growth to saturation, bigger index); larger radii merge views. Must be in
  // [0, 47]: the exact lookup enumerates floor(radius / 16) bit flips per
  // chunk.
  int radius_bits = 31;
  // Default kCells: at the vocabulary sizes a map reaches (the vocabulary
  // keeps growing with the map, by Heaps' law fitted on the samples in
  // bench/bow_workload.h) it is the lookup that stays usable;
  // bench/camera_detection_bench times one image's quantization with both
  // as the vocabulary grows. The price of being approximate is a few more
  // words and a little BoW retrieval precision, not the full pipeline's:
  // loopmap_image_eval --lookup exact|cells measures both on the RTAB-Map
  // samples (image_eval_rtabmap_test asserts the default's).
  BowLookup lookup = BowLookup::kCells;
  // kCells only. Default 1024 cells, 4 probed per lookup. Fewer probes miss
  // more words and cost precision (loopmap_image_eval --probe_cells); fewer
  // cells are cheaper while the vocabulary is small and dearer once it is
  // large, since a cell then holds more words (bench/camera_detection_bench).
  int cells = 1024;
  int probe_cells = 4;
  absl::Status Validate() const;
};

class BowVocabulary {
 public:
  static constexpr int kDescriptorBytes = 32;
  using Descriptor = std::array<uint64_t, 4>;

  explicit BowVocabulary(BowVocabularyOptions options = {});

  // One word per descriptor row: the nearest word within the radius, or
  // kNoBowWord. INVALID_ARGUMENT unless descriptors are CV_8U with 32 columns
  // (or empty).
  absl::StatusOr<std::vector<BowWordId>> Quantize(const cv::Mat& descriptors) const;

  // Like Quantize, but a row with no word within the radius becomes a new
  // word, so every entry is a valid word id.
  absl::StatusOr<std::vector<BowWordId>> QuantizeAndGrow(const cv::Mat& descriptors);

  size_t size() const { return words_.size(); }
  const BowVocabularyOptions& options() const { return options_; }
  const Descriptor& word(BowWordId id) const { return words_[id]; }
  size_t MemoryBytes() const;

 private:
  static constexpr int kChunks = 16;
  static constexpr uint32_t kEnd = 0xFFFFFFFFu;

  struct CellWord {
    Descriptor bits;
    BowWordId id;
  };
  // The nearest word within the radius (kNoBowWord if none) and, for kCells,
  // the cell a new word for `d` would join (-1: it starts a cell).
  BowWordId Nearest(const Descriptor& d, int* cell = nullptr) const;
  BowWordId NearestExact(const Descriptor& d) const;
  BowWordId NearestInCells(const Descriptor& d, int* cell) const;
  void AddWord(const Descriptor& d, int cell);

  BowVocabularyOptions options_;
  std::vector<Descriptor> words_;
  // heads_[chunk * 65536 + value] is the last word whose chunk equals value;
  // next_[word * kChunks + chunk] the previous one (singly linked buckets, so
  // growth needs no rehash and the fixed cost is one uint32 per bucket).
  std::vector<uint32_t> heads_;
  std::vector<uint32_t> next_;
  // All 16-bit masks with at most floor(radius / 16) bits set, by ascending
  // popcount (zero first).
  std::vector<uint16_t> flip_masks_;
  // kCells: cells_[c] holds its words' bits inline (a scan reads one
  // contiguous array); cells_[c][0] is the centre.
  std::vector<std::vector<CellWord>> cells_;
};

}  // namespace loopmap

#endif  // LOOPMAP_CORE_APPEARANCE_BOW_BOW_VOCABULARY_H_
