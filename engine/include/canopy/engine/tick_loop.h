#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <mutex>
#include <vector>

#include "canopy/engine/tree.h"
#include "canopy/engine/vocabulary.h"

namespace canopy::engine {

/// The one rule of when a tree is ticked, shared by TickLoop (one tree) and TickGroup (several on
/// one thread): at a fixed rate, and at once whenever it is woken (an asynchronous action
/// finished, a channel message arrived) or a timer node's deadline came (Tree::nextDeadline). A
/// reaction therefore never waits for the next period. Periodic ticks keep their phase: a
/// wake-up tick does not shift them, and missed periods are skipped rather than ticked in a
/// burst.
class TickSchedule {
 public:
  /// The first tick is due at `start`. `period` 0 means the tree's own tick period (100 ms when
  /// it has none).
  TickSchedule(Tree& tree, Duration period, Duration start);

  /// Ticks the tree if it is due at `now` or `woken`; returns whether it ticked.
  bool tickIfDue(Duration now, bool woken);
  /// When the tree is next due if nothing wakes it.
  Duration dueAt() const { return std::min(next_, tree_->nextDeadline()); }
  /// The next periodic tick comes one period after `now` (a robot's root finished: it starts
  /// again at the next period rather than at once).
  void restartAfter(Duration now) { next_ = now + period_; }

  Tree& tree() const { return *tree_; }
  Duration period() const { return period_; }
  NodeStatus status() const { return status_; }
  std::uint64_t ticks() const { return ticks_; }
  /// Ticks that happened between periods because of a wake-up or a timer deadline.
  std::uint64_t earlyTicks() const { return early_ticks_; }

 private:
  Tree* tree_;  ///< A pointer, so that a TickGroup's members can be moved.
  Duration period_;
  Duration next_;
  NodeStatus status_;
  std::uint64_t ticks_ = 0;
  std::uint64_t early_ticks_ = 0;
};

/// Ticks a tree by TickSchedule's rule until its root returns anything but RUNNING.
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

/// Several trees on one clock, ticked by one thread, each by TickSchedule's rule: the robots a
/// robot host process carries (docs/agents.md, "Several robots in one process"). Trees due at
/// the same instant (robots of one simulation share an epoch and a period) are ticked in one
/// wake-up, in the order they were added; a tree woken by its channel is ticked alone.
///
/// add() and remove() may be called from any thread while run() runs.
class TickGroup {
 public:
  using Id = std::uint64_t;
  /// Called on the ticking thread when a tree's root returned `status` (not RUNNING). True: tick
  /// it again from its next period; false: it leaves the group.
  using Finished = std::function<bool(NodeStatus status)>;

  explicit TickGroup(Clock& clock) : clock_(clock) {}
  TickGroup(const TickGroup&) = delete;
  TickGroup& operator=(const TickGroup&) = delete;
  /// The trees still in the group must still exist (remove them before they go).
  ~TickGroup();

  /// Adds `tree` (on this group's clock), first due at once. `period` 0: the tree's own.
  Id add(Tree& tree, Duration period, Finished finished);
  /// Takes the tree out; when it returns, the group no longer touches it (a tick of it in
  /// progress has ended). Unknown ids are ignored.
  void remove(Id id);
  /// Ticks until stop(), or until `limit` has passed on the clock.
  void run(Duration limit = Duration::max());
  /// Makes run() return after the pass in progress; callable from any thread.
  void stop();

  std::size_t size() const;
  /// Passes of the group's loop that ticked at least one tree (wake-ups that did work).
  std::uint64_t passes() const { return passes_; }

 private:
  struct Member {
    Id id;
    TickSchedule schedule;
    Finished finished;
  };

  Clock& clock_;
  WakeSignal wake_;  ///< Every member's signal forwards here.
  std::atomic<bool> stop_{false};
  mutable std::mutex mutex_;     ///< Held while a pass ticks; add/remove wait for it.
  std::vector<Member> members_;  // guarded by mutex_
  Id next_id_ = 1;               // guarded by mutex_
  std::atomic<std::uint64_t> passes_{0};
};

}  // namespace canopy::engine
