#include "core/appearance/bow/bow_bag.h"

#include <algorithm>

#include "absl/strings/str_format.h"

namespace loopmap {
namespace {

void PutVarint(uint64_t v, std::string* out) {
  while (v >= 0x80) {
    out->push_back(static_cast<char>((v & 0x7F) | 0x80));
    v >>= 7;
  }
  out->push_back(static_cast<char>(v));
}

bool GetVarint32(std::string_view* in, uint32_t* v) {
  uint64_t result = 0;
  for (int shift = 0; shift <= 28; shift += 7) {
    if (in->empty()) return false;
    const uint8_t byte = static_cast<uint8_t>(in->front());
    in->remove_prefix(1);
    result |= uint64_t{byte & 0x7Fu} << shift;
    if ((byte & 0x80) == 0) {
      if (result > 0xFFFFFFFFu) return false;
      *v = static_cast<uint32_t>(result);
      return true;
    }
  }
  return false;
}

}  // namespace

BowBag MakeBowBag(const std::vector<BowWordId>& words) {
  std::vector<BowWordId> sorted;
  sorted.reserve(words.size());
  for (BowWordId w : words) {
    if (w != kNoBowWord) sorted.push_back(w);
  }
  std::sort(sorted.begin(), sorted.end());
  BowBag bag;
  for (BowWordId w : sorted) {
    if (!bag.entries.empty() && bag.entries.back().word == w) {
      ++bag.entries.back().count;
    } else {
      bag.entries.push_back({w, 1});
    }
  }
  return bag;
}

absl::Status ValidateBowBag(const BowBag& bag) {
  for (size_t i = 0; i < bag.entries.size(); ++i) {
    const BowBag::Entry& e = bag.entries[i];
    if (e.word == kNoBowWord || e.count == 0 || (i > 0 && e.word <= bag.entries[i - 1].word)) {
      return absl::InvalidArgumentError(
          absl::StrFormat("bag entry %d (word %u, count %u) is not ascending, valid and non-zero",
                          i, e.word, e.count));
    }
  }
  return absl::OkStatus();
}

std::string EncodeBowBag(const BowBag& bag) {
  std::string out;
  PutVarint(bag.entries.size(), &out);
  uint64_t previous = 0;
  for (size_t i = 0; i < bag.entries.size(); ++i) {
    const uint64_t word = bag.entries[i].word;
    PutVarint(i == 0 ? word : word - previous, &out);
    PutVarint(bag.entries[i].count, &out);
    previous = word;
  }
  return out;
}

absl::StatusOr<BowBag> DecodeBowBag(std::string_view bytes) {
  const size_t total = bytes.size();
  uint32_t n = 0;
  if (!GetVarint32(&bytes, &n)) return absl::DataLossError("bow bag: bad entry count");
  // Each entry takes at least two bytes: bound before reserving.
  if (n > bytes.size() / 2) {
    return absl::DataLossError(
        absl::StrFormat("bow bag: %u entries cannot fit in %d bytes", n, total));
  }
  BowBag bag;
  bag.entries.reserve(n);
  uint64_t word = 0;
  for (uint32_t i = 0; i < n; ++i) {
    uint32_t delta = 0, count = 0;
    if (!GetVarint32(&bytes, &delta) || !GetVarint32(&bytes, &count)) {
      return absl::DataLossError(absl::StrFormat("bow bag: entry %u truncated", i));
    }
    if (i > 0 && delta == 0) {
      return absl::DataLossError(absl::StrFormat("bow bag: entry %u repeats a word", i));
    }
    word = (i == 0) ? delta : word + delta;
    if (word >= kNoBowWord || count == 0) {
      return absl::DataLossError(
          absl::StrFormat("bow bag: entry %u has word %d or zero count", i, word));
    }
    bag.entries.push_back({static_cast<BowWordId>(word), count});
  }
  if (!bytes.empty()) {
    return absl::DataLossError(absl::StrFormat("bow bag: %d trailing bytes", bytes.size()));
  }
  return bag;
}

}  // namespace loopmap
