#include "core/appearance/bow/bow_vocabulary.h"

#include <algorithm>
#include <bit>
#include <cstring>
#include <limits>

#include "absl/strings/str_format.h"

namespace loopmap {
namespace {

BowVocabulary::Descriptor RowOf(const cv::Mat& descriptors, int row) {
  BowVocabulary::Descriptor d;
  std::memcpy(d.data(), descriptors.ptr<uint8_t>(row), BowVocabulary::kDescriptorBytes);
  return d;
}

int Hamming(const BowVocabulary::Descriptor& a, const BowVocabulary::Descriptor& b) {
  return std::popcount(a[0] ^ b[0]) + std::popcount(a[1] ^ b[1]) + std::popcount(a[2] ^ b[2]) +
         std::popcount(a[3] ^ b[3]);
}

uint16_t ChunkOf(const BowVocabulary::Descriptor& d, int chunk) {
  return static_cast<uint16_t>(d[chunk / 4] >> (16 * (chunk % 4)));
}

absl::Status ValidateDescriptors(const cv::Mat& descriptors) {
  if (descriptors.empty()) return absl::OkStatus();
  if (descriptors.type() != CV_8U || descriptors.cols != BowVocabulary::kDescriptorBytes) {
    return absl::InvalidArgumentError(
        absl::StrFormat("bag of words needs ORB descriptors (CV_8U x 32), got type %d x %d columns",
                        descriptors.type(), descriptors.cols));
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status BowVocabularyOptions::Validate() const {
  if (radius_bits < 0 || radius_bits > 47) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "BowVocabularyOptions.radius_bits must be in [0, 47], got %d", radius_bits));
  }
  if (lookup != BowLookup::kExact && lookup != BowLookup::kCells) {
    return absl::InvalidArgumentError("BowVocabularyOptions.lookup is not a known enumerator");
  }
  if (cells < 1 || probe_cells < 1 || probe_cells > cells) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "BowVocabularyOptions.cells (%d) and probe_cells (%d) must satisfy 1 <= probe_cells <= "
        "cells",
        cells, probe_cells));
  }
  return absl::OkStatus();
}

BowVocabulary::BowVocabulary(BowVocabularyOptions options)
    : options_(options),
      heads_(options.lookup == BowLookup::kExact ? size_t{kChunks} << 16 : 0, kEnd) {
  // The flip masks serve the exact lookup only.
  const int max_flips = options_.lookup == BowLookup::kExact ? options_.radius_bits / kChunks : -1;
  for (int flips = 0; flips <= max_flips; ++flips) {
    for (uint32_t mask = 0; mask < (1u << 16); ++mask) {
      if (std::popcount(mask) == flips) flip_masks_.push_back(static_cast<uint16_t>(mask));
    }
  }
}

BowWordId BowVocabulary::Nearest(const Descriptor& d, int* cell) const {
  return options_.lookup == BowLookup::kCells ? NearestInCells(d, cell) : NearestExact(d);
}

BowWordId BowVocabulary::NearestInCells(const Descriptor& d, int* cell) const {
  // The probe_cells nearest centres (ties: the lower cell), by insertion into
  // a short sorted list.
  const size_t probes = static_cast<size_t>(options_.probe_cells);
  std::vector<std::pair<int, int>> nearest;  // (distance, cell)
  nearest.reserve(probes + 1);
  for (size_t c = 0; c < cells_.size(); ++c) {
    const std::pair<int, int> entry(Hamming(d, cells_[c][0].bits), static_cast<int>(c));
    if (nearest.size() == probes && entry >= nearest.back()) continue;
    nearest.insert(std::upper_bound(nearest.begin(), nearest.end(), entry), entry);
    if (nearest.size() > probes) nearest.pop_back();
  }
  int best_distance = options_.radius_bits + 1;
  BowWordId best = kNoBowWord;
  for (const auto& [unused, c] : nearest) {
    for (const CellWord& w : cells_[static_cast<size_t>(c)]) {
      const int distance = Hamming(d, w.bits);
      if (distance < best_distance ||
          (distance == best_distance && best != kNoBowWord && w.id < best)) {
        best_distance = distance;
        best = w.id;
      }
    }
  }
  if (cell != nullptr) {
    const bool room = static_cast<int>(cells_.size()) < options_.cells;
    *cell = room || nearest.empty() ? -1 : nearest.front().second;
  }
  return best;
}

BowWordId BowVocabulary::NearestExact(const Descriptor& d) const {
  int best_distance = options_.radius_bits + 1;
  BowWordId best = kNoBowWord;
  // Probe by increasing flip count. After all masks of <= f flips, every word
  // within 16 * (f + 1) - 1 bits has been seen (pigeonhole), so a best word
  // closer than that is exact and the costlier probes are skipped.
  size_t mask_begin = 0;
  for (int flips = 0; mask_begin < flip_masks_.size(); ++flips) {
    size_t mask_end = mask_begin;
    while (mask_end < flip_masks_.size() && std::popcount(flip_masks_[mask_end]) == flips) {
      ++mask_end;
    }
    for (int chunk = 0; chunk < kChunks; ++chunk) {
      const uint16_t value = ChunkOf(d, chunk);
      const uint32_t* table = heads_.data() + (size_t{static_cast<uint32_t>(chunk)} << 16);
      for (size_t m = mask_begin; m < mask_end; ++m) {
        for (uint32_t w = table[static_cast<uint16_t>(value ^ flip_masks_[m])]; w != kEnd;
             w = next_[size_t{w} * kChunks + chunk]) {
          const int distance = Hamming(d, words_[w]);
          if (distance < best_distance ||
              (distance == best_distance && best != kNoBowWord && w < best)) {
            best_distance = distance;
            best = w;
          }
        }
      }
    }
    if (best != kNoBowWord && best_distance < kChunks * (flips + 1)) break;
    mask_begin = mask_end;
  }
  return best;
}

void BowVocabulary::AddWord(const Descriptor& d, int cell) {
  const uint32_t id = static_cast<uint32_t>(words_.size());
  words_.push_back(d);
  if (options_.lookup == BowLookup::kCells) {
    if (cell < 0) {
      cells_.push_back({CellWord{d, id}});
    } else {
      cells_[static_cast<size_t>(cell)].push_back(CellWord{d, id});
    }
    return;
  }
  next_.resize(next_.size() + kChunks);
  for (int chunk = 0; chunk < kChunks; ++chunk) {
    uint32_t& head = heads_[(size_t{static_cast<uint32_t>(chunk)} << 16) + ChunkOf(d, chunk)];
    next_[size_t{id} * kChunks + chunk] = head;
    head = id;
  }
}

absl::StatusOr<std::vector<BowWordId>> BowVocabulary::Quantize(const cv::Mat& descriptors) const {
  if (absl::Status s = ValidateDescriptors(descriptors); !s.ok()) return s;
  std::vector<BowWordId> words(descriptors.rows);
  for (int r = 0; r < descriptors.rows; ++r) words[r] = Nearest(RowOf(descriptors, r));
  return words;
}

absl::StatusOr<std::vector<BowWordId>> BowVocabulary::QuantizeAndGrow(const cv::Mat& descriptors) {
  if (absl::Status s = ValidateDescriptors(descriptors); !s.ok()) return s;
  std::vector<BowWordId> words(descriptors.rows);
  for (int r = 0; r < descriptors.rows; ++r) {
    const Descriptor d = RowOf(descriptors, r);
    int cell = -1;
    BowWordId w = Nearest(d, &cell);
    if (w == kNoBowWord) {
      w = static_cast<BowWordId>(words_.size());
      AddWord(d, cell);
    }
    words[r] = w;
  }
  return words;
}

size_t BowVocabulary::MemoryBytes() const {
  size_t cells = cells_.capacity() * sizeof(std::vector<CellWord>);
  for (const std::vector<CellWord>& cell : cells_) cells += cell.capacity() * sizeof(CellWord);
  return words_.capacity() * sizeof(Descriptor) + heads_.capacity() * sizeof(uint32_t) +
         next_.capacity() * sizeof(uint32_t) + flip_masks_.capacity() * sizeof(uint16_t) + cells;
}

}  // namespace loopmap
