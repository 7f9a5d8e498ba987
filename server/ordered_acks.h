// OrderedAcks: the acks of one keyframe stream, delivered in the order the
// keyframes arrived even though they complete on other threads.
//
// The receiving thread Reserve()s a slot per keyframe (blocking while too many
// are in flight), completion callbacks Fill() slots from any thread, and a
// single consumer Next()s them in order. The first error ends the stream:
// Next() returns it and nothing after it.
// Thread-safety: all methods are safe from any thread.
#ifndef LOOPMAP_SERVER_ORDERED_ACKS_H_
#define LOOPMAP_SERVER_ORDERED_ACKS_H_

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>

#include "absl/base/thread_annotations.h"
#include "absl/status/statusor.h"
#include "loopmap/v1/map_service.pb.h"

namespace loopmap {

class OrderedAcks {
 public:
  using Result = absl::StatusOr<v1::KeyframeResult>;
  struct Slot {
    std::optional<Result> result;
  };

  explicit OrderedAcks(int max_in_flight) : max_in_flight_(max_in_flight) {}

  // A slot for the next keyframe; waits while max_in_flight are outstanding.
  // Returns null once the stream has failed (stop reading).
  std::shared_ptr<Slot> Reserve();
  void Fill(const std::shared_ptr<Slot>& slot, Result result);
  // No more slots will be reserved.
  void Finish();
  // The next result in order; nullopt when finished and drained.
  std::optional<Result> Next();
  bool failed() const;

 private:
  const int max_in_flight_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::shared_ptr<Slot>> slots_ ABSL_GUARDED_BY(mu_);
  bool finished_ ABSL_GUARDED_BY(mu_) = false;
  bool failed_ ABSL_GUARDED_BY(mu_) = false;
};

}  // namespace loopmap

#endif  // LOOPMAP_SERVER_ORDERED_ACKS_H_
