#include "canopy/runtime/clock.h"

#include <utility>

namespace canopy::runtime {

void WakeSignal::notify() {
  {
    std::lock_guard lock(mutex_);
    pending_ = true;
  }
  cv_.notify_one();
}

bool WakeSignal::consume() {
  std::lock_guard lock(mutex_);
  return std::exchange(pending_, false);
}

bool WakeSignal::waitUntil(std::chrono::steady_clock::time_point deadline) {
  std::unique_lock lock(mutex_);
  cv_.wait_until(lock, deadline, [this] { return pending_; });
  return std::exchange(pending_, false);
}

SteadyClock::SteadyClock() : origin_(std::chrono::steady_clock::now()) {}

Duration SteadyClock::now() const {
  return std::chrono::duration_cast<Duration>(std::chrono::steady_clock::now() - origin_);
}

bool SteadyClock::sleepUntil(Duration deadline, WakeSignal& wake) {
  if (deadline == Duration::max()) deadline = now() + std::chrono::hours(24);
  return wake.waitUntil(origin_ + deadline);
}

void MockClock::set(Duration t) {
  // Events run in time order, each seeing the clock at its own time.
  while (!events_.empty() && events_.begin()->first <= t) {
    auto event = events_.extract(events_.begin());
    if (event.key() > now_) now_ = event.key();
    event.mapped()();
  }
  if (t > now_) now_ = t;
}

void MockClock::at(Duration t, std::function<void()> event) {
  events_.emplace(t, std::move(event));
}

bool MockClock::sleepUntil(Duration deadline, WakeSignal& wake) {
  if (wake.consume()) return true;
  while (!events_.empty() && events_.begin()->first <= deadline) {
    auto event = events_.extract(events_.begin());
    if (event.key() > now_) now_ = event.key();
    event.mapped()();
    if (wake.consume()) return true;
  }
  if (deadline == Duration::max()) return false;  // nothing will ever happen
  if (deadline > now_) now_ = deadline;
  return false;
}

}  // namespace canopy::runtime
