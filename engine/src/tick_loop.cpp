#include "canopy/engine/tick_loop.h"

#include <algorithm>

namespace canopy::engine {

namespace {

Duration effectivePeriod(const Tree& tree, Duration period) {
  if (period > Duration{0}) return period;
  if (tree.tickPeriod() > Duration{0}) return tree.tickPeriod();
  return std::chrono::milliseconds(100);
}

}  // namespace

TickSchedule::TickSchedule(Tree& tree, Duration period, Duration start)
    : tree_(&tree), period_(effectivePeriod(tree, period)), next_(start), status_(tree.status()) {}

bool TickSchedule::tickIfDue(Duration now, bool woken) {
  const bool due = now >= next_;
  if (!due && !woken && now < tree_->nextDeadline()) return false;
  status_ = tree_->tickOnce();
  ++ticks_;
  if (!due) ++early_ticks_;
  if (due) {
    next_ += period_;
    if (next_ <= now) next_ = now + period_;  // skip missed periods instead of bursting
  }
  return true;
}

TickLoop::TickLoop(Tree& tree, Duration period)
    : tree_(tree), period_(effectivePeriod(tree, period)) {}

void TickLoop::stop() {
  stop_ = true;
  tree_.wakeSignal().notify();
}

NodeStatus TickLoop::run(Duration limit) {
  Clock& clock = tree_.clock();
  WakeSignal& wake = tree_.wakeSignal();
  const Duration start = clock.now();
  const Duration end = limit >= Duration::max() - start ? Duration::max() : start + limit;
  TickSchedule schedule(tree_, period_, start);
  bool woken = false;
  while (!stop_) {
    const Duration now = clock.now();
    if (now >= end) break;
    if (schedule.tickIfDue(now, woken) && schedule.status() != NodeStatus::Running) break;
    woken = clock.sleepUntil(std::min(schedule.dueAt(), end), wake);
  }
  ticks_ = schedule.ticks();
  early_ticks_ = schedule.earlyTicks();
  return schedule.status();
}

TickGroup::~TickGroup() {
  std::lock_guard lock(mutex_);
  for (Member& m : members_) m.schedule.tree().wakeSignal().forwardTo(nullptr);
}

TickGroup::Id TickGroup::add(Tree& tree, Duration period, Finished finished) {
  Id id = 0;
  {
    std::lock_guard lock(mutex_);
    id = next_id_++;
    members_.push_back({id, TickSchedule(tree, period, clock_.now()), std::move(finished)});
    tree.wakeSignal().forwardTo(&wake_);
  }
  wake_.notify();  // the loop may sleep until a later instant
  return id;
}

void TickGroup::remove(Id id) {
  std::lock_guard lock(mutex_);
  const auto it =
      std::find_if(members_.begin(), members_.end(), [id](const Member& m) { return m.id == id; });
  if (it == members_.end()) return;
  it->schedule.tree().wakeSignal().forwardTo(nullptr);
  members_.erase(it);
}

void TickGroup::stop() {
  stop_ = true;
  wake_.notify();
}

std::size_t TickGroup::size() const {
  std::lock_guard lock(mutex_);
  return members_.size();
}

void TickGroup::run(Duration limit) {
  const Duration start = clock_.now();
  const Duration end = limit >= Duration::max() - start ? Duration::max() : start + limit;
  while (!stop_) {
    const Duration now = clock_.now();
    if (now >= end) break;
    Duration due = end;
    {
      std::lock_guard lock(mutex_);
      bool ticked = false;
      for (std::size_t i = 0; i < members_.size();) {
        Member& m = members_[i];
        // Each tree's own signal says whether it was the one woken.
        const bool woken = m.schedule.tree().wakeSignal().consume();
        if (m.schedule.tickIfDue(now, woken)) {
          ticked = true;
          if (m.schedule.status() != NodeStatus::Running) {
            if (!m.finished || !m.finished(m.schedule.status())) {
              m.schedule.tree().wakeSignal().forwardTo(nullptr);
              members_.erase(members_.begin() + static_cast<std::ptrdiff_t>(i));
              continue;
            }
            m.schedule.restartAfter(now);
          }
        }
        due = std::min(due, m.schedule.dueAt());
        ++i;
      }
      if (ticked) ++passes_;
    }
    clock_.sleepUntil(due, wake_);
  }
}

}  // namespace canopy::engine
