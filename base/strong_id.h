// StrongId<Tag>: an int64 that only compares with ids of the same kind, so a
// NodeId can never be passed where a ClosureId is expected.
#ifndef LOOPMAP_BASE_STRONG_ID_H_
#define LOOPMAP_BASE_STRONG_ID_H_

#include <compare>
#include <cstdint>
#include <functional>
#include <ostream>

namespace loopmap {

template <typename Tag>
class StrongId {
 public:
  constexpr StrongId() = default;
  constexpr explicit StrongId(int64_t value) : value_(value) {}

  constexpr int64_t value() const { return value_; }
  constexpr bool valid() const { return value_ >= 0; }

  friend constexpr auto operator<=>(StrongId, StrongId) = default;
  friend std::ostream& operator<<(std::ostream& os, StrongId id) { return os << id.value_; }

  template <typename H>
  friend H AbslHashValue(H h, StrongId id) {
    return H::combine(std::move(h), id.value_);
  }

 private:
  int64_t value_ = -1;  // -1 means "no id".
};

struct MapIdTag {};
struct NodeIdTag {};
struct ClosureIdTag {};
struct VersionIdTag {};
using MapId = StrongId<MapIdTag>;
using NodeId = StrongId<NodeIdTag>;
using ClosureId = StrongId<ClosureIdTag>;
using VersionId = StrongId<VersionIdTag>;

}  // namespace loopmap

template <typename Tag>
struct std::hash<loopmap::StrongId<Tag>> {
  size_t operator()(loopmap::StrongId<Tag> id) const { return std::hash<int64_t>{}(id.value()); }
};

#endif  // LOOPMAP_BASE_STRONG_ID_H_
