// StreamPaced: streams KeyframeFactory keyframes through MapClient with at
// most `window` unacked keyframes in flight, so a test that acts on the N-th
// ack (kill, terminate) is sure the stream is still mid-way at that moment.
//
// Thread-safety: as MapClient::StreamKeyframes; `on_ack` runs on the calling
// thread, `control` may be changed from on_ack.
#ifndef LOOPMAP_TESTS_TESTING_PACED_STREAM_H_
#define LOOPMAP_TESTS_TESTING_PACED_STREAM_H_

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>

#include "client/map_client.h"
#include "tests/testing/keyframe_factory.h"

namespace loopmap::testing {

struct PacedStreamControl {
  // Set to stop sending (the stream then ends with WritesDone).
  std::atomic<bool> stop{false};
  // Set to send the rest without waiting for acks (up to `unpaced_budget`
  // more keyframes), e.g. while the server shuts down, so no send waits on
  // an ack that will never come.
  std::atomic<bool> unpaced{false};
  int64_t unpaced_budget = 0;
};

// Streams seqs [first, end). A send waits for acks at most `stall_timeout`.
inline StreamSummary StreamPaced(
    MapClient& client, const KeyframeFactory& factory, int64_t first, int64_t end, int window,
    const std::function<void(const v1::KeyframeResult&)>& on_ack, PacedStreamControl* control,
    std::chrono::milliseconds stall_timeout = std::chrono::seconds(60)) {
  std::mutex mu;
  std::condition_variable cv;
  int64_t acked = 0;
  int64_t next = first;
  int64_t unpaced_sent = 0;
  auto next_keyframe = [&](v1::Keyframe* keyframe) {
    std::unique_lock<std::mutex> lock(mu);
    auto may_send = [&] {
      return control->stop || control->unpaced || (next - first) - acked < window;
    };
    if (!cv.wait_for(lock, stall_timeout, may_send)) return false;
    if (control->stop || next >= end) return false;
    if (control->unpaced && unpaced_sent++ >= control->unpaced_budget) return false;
    *keyframe = factory.Make(next++);
    return true;
  };
  auto ack = [&](const v1::KeyframeResult& result) {
    on_ack(result);
    {
      std::lock_guard<std::mutex> lock(mu);
      ++acked;
    }
    cv.notify_all();
  };
  return client.StreamKeyframes(next_keyframe, ack);
}

}  // namespace loopmap::testing

#endif  // LOOPMAP_TESTS_TESTING_PACED_STREAM_H_
