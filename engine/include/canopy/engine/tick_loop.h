#pragma once

#include <atomic>
#include <cstdint>

#include "canopy/engine/tree.h"
#include "canopy/engine/vocabulary.h"

namespace canopy::engine {

/// Ticks a tree at a fixed rate, and at once whenever it is woken: an asynchronous action
/// finished (Waker::wake), a channel message arrived, or a timer node's deadline came
/// (Tree::nextDeadline). A reaction therefore never waits for the next period. Periodic ticks
/// keep their phase: a wake-up tick does not shift them, and missed periods are skipped rather
/// than ticked in a burst.
///
/// With a MockClock the loop never blocks: waiting jumps the clock to the next deadline or
/// scheduled event, so tests of many simulated seconds run in microseconds.
class TickLoop {
 public:
  /// `period` 0 means the tree's own tick period.
  explicit TickLoop(Tree& tree, Duration period = Duration{0});

  /// Ticks until the root returns anything but RUNNING, stop() is called, or `limit` has passed
  /// on the tree's clock. Returns the root's last status (IDLE if it was never ticked).
  NodeStatus run(Duration limit = Duration::max());
  /// Makes run() return after the tick in progress (or at once, if it has not started);
  /// callable from any thread.
  void stop();

  std::uint64_t ticks() const { return ticks_; }
  /// Ticks that happened between periods because of a wake-up or a timer deadline.
  std::uint64_t earlyTicks() const { return early_ticks_; }

 private:
  Tree& tree_;
  Duration period_;
  std::atomic<bool> stop_{false};
  std::uint64_t ticks_ = 0;
  std::uint64_t early_ticks_ = 0;
};

}  // namespace canopy::engine
