#pragma once

#include <atomic>
#include <climits>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>

#include "canopy/engine/vocabulary.h"

namespace canopy::engine {

/// Tells a waiting tick loop that something happened (an asynchronous action finished, a message
/// arrived) and the tree should be ticked now rather than at the next period. Thread-safe.
class WakeSignal {
 public:
  void notify();
  /// True (and clears it) if notify() was called since the last consume.
  bool consume();
  /// Blocks until notified or until `deadline` of std::chrono::steady_clock; consumes the
  /// notification. Returns true when notified.
  bool waitUntil(std::chrono::steady_clock::time_point deadline);
  /// Every notify() from now on also notifies `target` (null: none): the trees of a TickGroup
  /// wake the group's one thread. `target` must outlive the forwarding.
  void forwardTo(WakeSignal* target);

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  bool pending_ = false;
  WakeSignal* target_ = nullptr;  // guarded by mutex_
};

/// The time source of one tree and its tick loop. Time points are nanoseconds since the
/// clock's own origin.
class Clock {
 public:
  virtual ~Clock() = default;
  virtual Duration now() const = 0;
  /// Returns at `deadline` or earlier when `wake` is notified; true if woken.
  virtual bool sleepUntil(Duration deadline, WakeSignal& wake) = 0;
};

/// std::chrono::steady_clock, origin at construction.
class SteadyClock final : public Clock {
 public:
  SteadyClock();
  Duration now() const override;
  bool sleepUntil(Duration deadline, WakeSignal& wake) override;

 private:
  std::chrono::steady_clock::time_point origin_;
};

/// std::chrono::steady_clock run `speed` times faster, origin at a given steady_clock instant.
/// Every agent of one simulation gets the same origin and speed (CLOCK_MONOTONIC is shared by
/// the processes of a machine), so their clocks agree and a 2 s Wait lasts 2 s of simulated time.
///
/// A clock made without an origin stands at 0 until start() gives it one: `canopy sim` starts
/// its agents so, and starts every clock at one origin once the whole fleet is ready, so that
/// simulated time (a scenario's events, --duration) does not count a start-up that a busy
/// machine makes long. Until then a sleep lasts until the clock starts and then its deadline
/// (it checks every 20 ms, which costs only while starting); a wake-up ends it as always.
class ScaledClock final : public Clock {
 public:
  ScaledClock(std::chrono::steady_clock::time_point origin, double speed);
  explicit ScaledClock(double speed);
  /// Gives a clock made without an origin its origin; false (and no change) if it has one.
  /// Thread-safe.
  bool start(std::chrono::steady_clock::time_point origin);
  bool started() const { return origin_ns_.load(std::memory_order_acquire) != kNotStarted; }
  Duration now() const override;
  bool sleepUntil(Duration deadline, WakeSignal& wake) override;
  double speed() const { return speed_; }

 private:
  static constexpr std::int64_t kNotStarted = INT64_MIN;
  std::atomic<std::int64_t> origin_ns_;  ///< steady_clock's nanoseconds, or kNotStarted.
  double speed_;
};

/// A clock tests drive by hand: time moves only through advance()/set() or while a tick loop
/// "sleeps", which jumps straight to the deadline. Events scheduled with at() run when time
/// reaches them, so a test can say "a message arrives at t = 30 ms" without any real waiting.
class MockClock final : public Clock {
 public:
  explicit MockClock(Duration start = Duration{0}) : now_(start) {}
  Duration now() const override { return now_; }
  void set(Duration t);
  void advance(Duration d) { set(now_ + d); }
  /// Runs `event` when time reaches `t` (in set(), advance() or sleepUntil()).
  void at(Duration t, std::function<void()> event);
  bool sleepUntil(Duration deadline, WakeSignal& wake) override;

 private:
  Duration now_;
  std::multimap<Duration, std::function<void()>> events_;
};

}  // namespace canopy::engine
