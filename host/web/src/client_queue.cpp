// A stream's bounded queue (live_server.hpp).
#include "ahrs/web/live_server.hpp"

namespace ahrs::web {

void ClientQueue::push(std::string event) {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (closed_) return;
    if (events_.size() >= capacity_) {
      events_.pop_front();
      dropped_.fetch_add(1);
    }
    events_.push_back(std::move(event));
  }
  ready_.notify_one();
}

std::optional<std::string> ClientQueue::pop(std::chrono::milliseconds wait) {
  std::unique_lock<std::mutex> lock(mutex_);
  ready_.wait_for(lock, wait, [this] { return closed_ || !events_.empty(); });
  if (closed_ || events_.empty()) return std::nullopt;
  std::string e = std::move(events_.front());
  events_.pop_front();
  return e;
}

void ClientQueue::close() {
  {
    const std::lock_guard<std::mutex> lock(mutex_);
    closed_ = true;
    events_.clear();
  }
  ready_.notify_all();
}

bool ClientQueue::closed() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return closed_;
}

std::size_t ClientQueue::size() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return events_.size();
}

}  // namespace ahrs::web
