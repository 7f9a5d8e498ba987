#include "client/sim/lockstep_stream.h"

#include <utility>

#include "absl/strings/str_cat.h"

namespace loopmap::sim {

LockstepStream::LockstepStream(MapClient& client, LockstepStreamOptions options)
    : client_(client), options_(options), thread_([this] { Run(); }) {}

LockstepStream::~LockstepStream() { Close().IgnoreError(); }

void LockstepStream::Run() {
  const StreamSummary summary = client_.StreamKeyframes(
      // Called on the stream's sender thread: blocks until the robot has the
      // next keyframe ready (or is done).
      [this](v1::Keyframe* keyframe) {
        std::unique_lock<std::mutex> lock(mu_);
        cv_.wait(lock, [this] { return outgoing_.has_value() || closing_; });
        if (!outgoing_) return false;
        *keyframe = *std::move(outgoing_);
        outgoing_.reset();
        return true;
      },
      [this](const v1::KeyframeResult& ack) {
        std::lock_guard<std::mutex> lock(mu_);
        acks_.push_back(ack);
        cv_.notify_all();
      },
      /*max_in_flight=*/1);
  std::lock_guard<std::mutex> lock(mu_);
  finished_ = true;
  stream_status_ = summary.status;
  cv_.notify_all();
}

absl::StatusOr<v1::KeyframeResult> LockstepStream::Exchange(const v1::Keyframe& keyframe) {
  std::unique_lock<std::mutex> lock(mu_);
  if (finished_ || closing_) {
    return absl::FailedPreconditionError(
        absl::StrCat("keyframe stream already ended: ", stream_status_.ToString()));
  }
  outgoing_ = keyframe;
  cv_.notify_all();
  return AwaitAck(keyframe, lock);
}

absl::StatusOr<v1::KeyframeResult> LockstepStream::AwaitAck(const v1::Keyframe& keyframe,
                                                            std::unique_lock<std::mutex>& lock) {
  const auto deadline = std::chrono::steady_clock::now() + options_.ack_timeout;
  auto arrived = [this]()
                     ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_) { return !acks_.empty() || finished_; };
  while (!cv_.wait_for(lock, options_.probe_every, arrived)) {
    absl::Status failure;
    if (std::chrono::steady_clock::now() >= deadline) {
      failure = absl::DeadlineExceededError(absl::StrCat("no ack for keyframe seq ", keyframe.seq(),
                                                         " within ", options_.ack_timeout.count(),
                                                         " ms"));
    } else {
      lock.unlock();
      const absl::Status probe =
          client_.GetNavigationTarget(keyframe.map(), keyframe.robot_id()).status();
      lock.lock();
      if (arrived()) break;
      if (absl::IsUnavailable(probe)) {
        failure =
            absl::UnavailableError(absl::StrCat("no ack for keyframe seq ", keyframe.seq(),
                                                ": server unavailable (", probe.message(), ")"));
      }
    }
    if (!failure.ok()) {
      closing_ = true;  // Releases the sender, which ends the stream.
      cv_.notify_all();
      return failure;
    }
  }
  if (acks_.empty()) {
    // Named as the probe's failure is: which of the two sees the server die
    // first is a matter of timing.
    return absl::UnavailableError(absl::StrCat("no ack for keyframe seq ", keyframe.seq(),
                                               ": the stream ended (", stream_status_.ToString(),
                                               ")"));
  }
  v1::KeyframeResult ack = std::move(acks_.front());
  acks_.pop_front();
  return ack;
}

absl::Status LockstepStream::Close() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    closing_ = true;
    cv_.notify_all();
  }
  if (thread_.joinable()) thread_.join();
  std::lock_guard<std::mutex> lock(mu_);
  return stream_status_;
}

}  // namespace loopmap::sim
