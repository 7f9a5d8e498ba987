// FaultInjector: the seam through which a test makes the store or a map's
// writer fail at a named point (LevelDB's Env idea). Production code holds a
// null injector and never consults the environment; tests pass one in, or run
// tests/testing/faulty_loopmapd, whose injector kills the process at a point.
//
// Thread-safety: At() is called from the store's and the writer's threads;
// an injector must be safe to call concurrently.
#ifndef LOOPMAP_BASE_FAULT_INJECTION_H_
#define LOOPMAP_BASE_FAULT_INJECTION_H_

#include <optional>
#include <string_view>

#include "absl/status/status.h"

namespace loopmap {

enum class FaultPoint {
  // A store transaction is built and about to commit: an error here is the
  // commit's failure, and nothing of the transaction is written.
  kBeforeCommit,
  // A store transaction is durable but Commit has not returned: the caller
  // sees the error although the data is on disk (an ack lost in flight).
  kAfterCommit,
  // A restoration's rewind and replay are computed in memory and nothing is
  // committed yet.
  kRestorationComputed,
};

// "before_commit", "after_commit", "restoration_computed".
std::string_view FaultPointName(FaultPoint point);
std::optional<FaultPoint> FaultPointFromName(std::string_view name);

class FaultInjector {
 public:
  virtual ~FaultInjector() = default;
  // OK to go on; an error is returned by the operation at `point` as its own.
  virtual absl::Status At(FaultPoint point) = 0;
};

// What the store and the session call: OK without an injector.
inline absl::Status InjectFault(FaultInjector* faults, FaultPoint point) {
  return faults == nullptr ? absl::OkStatus() : faults->At(point);
}

}  // namespace loopmap

#endif  // LOOPMAP_BASE_FAULT_INJECTION_H_
