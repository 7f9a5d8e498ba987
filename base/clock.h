// Clock: the one source of wall time. Passed in, never a global, so tests can
// pin time. Implementations are thread-safe.
#ifndef LOOPMAP_BASE_CLOCK_H_
#define LOOPMAP_BASE_CLOCK_H_

#include <atomic>
#include <cstdint>

namespace loopmap {

class Clock {
 public:
  virtual ~Clock() = default;
  // Microseconds since the Unix epoch.
  virtual int64_t NowMicros() const = 0;
};

// The system's real-time clock.
class SystemClock final : public Clock {
 public:
  int64_t NowMicros() const override;
};

// A clock that only moves when told to; for tests.
class FakeClock final : public Clock {
 public:
  explicit FakeClock(int64_t start_micros = 0) : now_(start_micros) {}
  int64_t NowMicros() const override { return now_.load(); }
  void Advance(int64_t micros) { now_ += micros; }

 private:
  std::atomic<int64_t> now_;
};

}  // namespace loopmap

#endif  // LOOPMAP_BASE_CLOCK_H_
