// BowBag: the bag of visual words of one node (word id -> occurrence count),
// and its byte encoding for persistence.
//
// A bag holds raw term counts, not weights: tf-idf weights depend on the
// whole map (idf changes as nodes arrive), so they are derived by BowIndex and
// never persisted. Encoding: varint entry count, then per entry the varint
// delta of the word id from the previous one (ids strictly ascend) and the
// varint count. Decode rejects anything else with DATA_LOSS, so it is safe on
// outside bytes.
//
// Pure value type and pure functions; thread-safe.
#ifndef LOOPMAP_CORE_APPEARANCE_BOW_BOW_BAG_H_
#define LOOPMAP_CORE_APPEARANCE_BOW_BOW_BAG_H_

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/appearance/bow/bow_vocabulary.h"

namespace loopmap {

struct BowBag {
  struct Entry {
    BowWordId word = 0;
    uint32_t count = 0;  // >= 1.
    friend bool operator==(const Entry&, const Entry&) = default;
  };
  // Strictly ascending by word, every count >= 1.
  std::vector<Entry> entries;
  friend bool operator==(const BowBag&, const BowBag&) = default;
};

// Counts `words`; kNoBowWord entries (descriptors with no word in range) are
// skipped.
BowBag MakeBowBag(const std::vector<BowWordId>& words);

// OK iff words strictly ascend, no word is kNoBowWord and every count >= 1;
// INVALID_ARGUMENT otherwise.
absl::Status ValidateBowBag(const BowBag& bag);

std::string EncodeBowBag(const BowBag& bag);
// DATA_LOSS on truncated or trailing bytes, an overlong varint, a zero count,
// non-ascending or overflowing word ids.
absl::StatusOr<BowBag> DecodeBowBag(std::string_view bytes);

}  // namespace loopmap

#endif  // LOOPMAP_CORE_APPEARANCE_BOW_BOW_BAG_H_
