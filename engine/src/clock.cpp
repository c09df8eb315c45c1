#include "canopy/engine/clock.h"

#include <utility>

namespace canopy::engine {

void WakeSignal::notify() {
  WakeSignal* target = nullptr;
  {
    std::lock_guard lock(mutex_);
    pending_ = true;
    target = target_;
  }
  cv_.notify_one();
  if (target) target->notify();
}

void WakeSignal::forwardTo(WakeSignal* target) {
  std::lock_guard lock(mutex_);
  target_ = target;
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

ScaledClock::ScaledClock(std::chrono::steady_clock::time_point origin, double speed)
    : origin_ns_(std::chrono::nanoseconds(origin.time_since_epoch()).count()),
      speed_(speed > 0 ? speed : 1.0) {}

ScaledClock::ScaledClock(double speed) : origin_ns_(kNotStarted), speed_(speed > 0 ? speed : 1.0) {}

bool ScaledClock::start(std::chrono::steady_clock::time_point origin) {
  std::int64_t expected = kNotStarted;
  return origin_ns_.compare_exchange_strong(
      expected, std::chrono::nanoseconds(origin.time_since_epoch()).count(),
      std::memory_order_acq_rel);
}

Duration ScaledClock::now() const {
  const std::int64_t origin = origin_ns_.load(std::memory_order_acquire);
  if (origin == kNotStarted) return Duration{0};
  const std::int64_t real =
      std::chrono::nanoseconds(std::chrono::steady_clock::now().time_since_epoch()).count() -
      origin;
  // Before its origin (a clock started at an instant to come) the clock stands at 0 too.
  if (real <= 0) return Duration{0};
  return Duration{static_cast<Duration::rep>(static_cast<double>(real) * speed_)};
}

bool ScaledClock::sleepUntil(Duration deadline, WakeSignal& wake) {
  while (!started()) {
    if (wake.waitUntil(std::chrono::steady_clock::now() + std::chrono::milliseconds(20))) {
      return true;
    }
  }
  if (deadline == Duration::max()) deadline = now() + std::chrono::hours(24);
  const auto real = std::chrono::nanoseconds(
      static_cast<std::chrono::nanoseconds::rep>(static_cast<double>(deadline.count()) / speed_));
  const std::chrono::steady_clock::time_point origin{
      std::chrono::nanoseconds(origin_ns_.load(std::memory_order_acquire))};
  return wake.waitUntil(origin + real);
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

}  // namespace canopy::engine
