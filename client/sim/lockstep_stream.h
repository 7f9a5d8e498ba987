// KeyframeExchange: send one keyframe, wait for its ack -- the closed-loop
// robot's view of the server (it must obey each ack before it moves on).
// LockstepStream implements it over MapClient::StreamKeyframes, keeping one
// stream open for the whole run with exactly one keyframe in flight.
//
// Thread-safety: an exchange is driven from one thread; LockstepStream runs
// the stream on a thread of its own and hands keyframes and acks across.
#ifndef LOOPMAP_CLIENT_SIM_LOCKSTEP_STREAM_H_
#define LOOPMAP_CLIENT_SIM_LOCKSTEP_STREAM_H_

#include <chrono>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <optional>
#include <thread>

#include "absl/base/thread_annotations.h"
#include "absl/status/statusor.h"
#include "client/map_client.h"
#include "loopmap/v1/map_service.pb.h"

namespace loopmap::sim {

class KeyframeExchange {
 public:
  virtual ~KeyframeExchange() = default;
  // The ack of `keyframe`, or why none came.
  virtual absl::StatusOr<v1::KeyframeResult> Exchange(const v1::Keyframe& keyframe) = 0;
};

struct LockstepStreamOptions {
  // An ack slower than this ends the stream with DEADLINE_EXCEEDED.
  std::chrono::milliseconds ack_timeout{120'000};
  // While an ack is awaited longer than this, the server is probed with a
  // unary call (GetNavigationTarget) at this interval: a stream whose server
  // died is otherwise only noticed when the next keyframe is written, and the
  // robot writes nothing until it has the ack. An UNAVAILABLE probe ends the
  // stream at once.
  std::chrono::milliseconds probe_every{1'000};
};

class LockstepStream final : public KeyframeExchange {
 public:
  // `client` must outlive the stream.
  explicit LockstepStream(MapClient& client, LockstepStreamOptions options = {});
  // Closes the stream (see Close()).
  ~LockstepStream() override;
  LockstepStream(const LockstepStream&) = delete;
  LockstepStream& operator=(const LockstepStream&) = delete;

  absl::StatusOr<v1::KeyframeResult> Exchange(const v1::Keyframe& keyframe) override;
  // Half-closes the stream, waits for the server to finish it and returns how
  // it ended. Idempotent.
  absl::Status Close();

 private:
  void Run();
  // Waits for the ack of `keyframe`, probing the server while it is late.
  absl::StatusOr<v1::KeyframeResult> AwaitAck(const v1::Keyframe& keyframe,
                                              std::unique_lock<std::mutex>& lock)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);

  MapClient& client_;
  const LockstepStreamOptions options_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::optional<v1::Keyframe> outgoing_ ABSL_GUARDED_BY(mu_);
  std::deque<v1::KeyframeResult> acks_ ABSL_GUARDED_BY(mu_);
  bool closing_ ABSL_GUARDED_BY(mu_) = false;
  bool finished_ ABSL_GUARDED_BY(mu_) = false;
  absl::Status stream_status_ ABSL_GUARDED_BY(mu_);
  std::thread thread_;
};

}  // namespace loopmap::sim

#endif  // LOOPMAP_CLIENT_SIM_LOCKSTEP_STREAM_H_
