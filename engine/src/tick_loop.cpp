#include "canopy/engine/tick_loop.h"

#include <algorithm>

namespace canopy::engine {

TickLoop::TickLoop(Tree& tree, Duration period)
    : tree_(tree), period_(period > Duration{0} ? period : tree.tickPeriod()) {
  if (period_ <= Duration{0}) period_ = std::chrono::milliseconds(100);
}

void TickLoop::stop() {
  stop_ = true;
  tree_.wakeSignal().notify();
}

NodeStatus TickLoop::run(Duration limit) {
  Clock& clock = tree_.clock();
  WakeSignal& wake = tree_.wakeSignal();
  const Duration start = clock.now();
  const Duration end = limit >= Duration::max() - start ? Duration::max() : start + limit;
  Duration next = start;
  NodeStatus status = tree_.status();
  bool woken = false;
  while (!stop_) {
    const Duration now = clock.now();
    if (now >= end) break;
    const bool due = now >= next;
    if (due || woken || now >= tree_.nextDeadline()) {
      status = tree_.tickOnce();
      ++ticks_;
      if (!due) ++early_ticks_;
      if (due) {
        next += period_;
        if (next <= now) next = now + period_;  // skip missed periods instead of bursting
      }
      if (status != NodeStatus::Running) break;
    }
    woken = clock.sleepUntil(std::min({next, tree_.nextDeadline(), end}), wake);
  }
  return status;
}

}  // namespace canopy::engine
