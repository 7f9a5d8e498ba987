#include "server/ordered_acks.h"

namespace loopmap {

std::shared_ptr<OrderedAcks::Slot> OrderedAcks::Reserve() {
  std::unique_lock<std::mutex> lock(mu_);
  cv_.wait(lock, [&] { return failed_ || static_cast<int>(slots_.size()) < max_in_flight_; });
  if (failed_) return nullptr;
  slots_.push_back(std::make_shared<Slot>());
  return slots_.back();
}

void OrderedAcks::Fill(const std::shared_ptr<Slot>& slot, Result result) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    slot->result = std::move(result);
  }
  cv_.notify_all();
}

void OrderedAcks::Finish() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    finished_ = true;
  }
  cv_.notify_all();
}

bool OrderedAcks::failed() const {
  std::lock_guard<std::mutex> lock(mu_);
  return failed_;
}

std::optional<OrderedAcks::Result> OrderedAcks::Next() {
  std::unique_lock<std::mutex> lock(mu_);
  cv_.wait(lock, [&] {
    return failed_ || (!slots_.empty() && slots_.front()->result) || (finished_ && slots_.empty());
  });
  if (failed_ || slots_.empty()) return std::nullopt;
  Result result = std::move(*slots_.front()->result);
  slots_.pop_front();
  if (!result.ok()) {
    // Later acks are dropped: the stream ends with this error. Their keyframes
    // may still commit; a client resending them gets duplicate acks.
    failed_ = true;
  }
  lock.unlock();
  cv_.notify_all();
  return result;
}

}  // namespace loopmap
