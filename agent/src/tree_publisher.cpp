#include "tree_publisher.h"

#include <fmt/format.h>

#include <bit>
#include <cstdio>
#include <string>
#include <type_traits>

#include "canopy/engine/blackboard.h"
#include "canopy/format/detail/type_dispatch.h"
#include "canopy/format/status.h"

namespace canopy::agent {

namespace {

/// Bit-equal for doubles, so a NaN in a slot is not a change every period.
template <class T>
bool sameValue(const T& a, const T& b) {
  if constexpr (std::is_same_v<T, double>) {
    return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
  } else if constexpr (std::is_same_v<T, std::vector<double>>) {
    if (a.size() != b.size()) return false;
    for (std::size_t i = 0; i < a.size(); ++i) {
      if (!sameValue(a[i], b[i])) return false;
    }
    return true;
  } else {
    return a == b;
  }
}

/// Whether the slot at `raw`, of type `type`, holds `copy`; compares in place, allocating nothing.
bool holds(const std::byte* raw, format::ValueType type, const format::Value& copy) {
  return format::detail::visitType(type, [&]<class T>(std::type_identity<T>) {
    if constexpr (std::is_same_v<T, std::any>) {
      return true;  // opaque slots are not tracked
    } else {
      const T* held = copy.get<T>();
      return held && sameValue(*reinterpret_cast<const T*>(raw), *held);
    }
  });
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// NodeLetters

TreePublisher::NodeLetters::NodeLetters(std::size_t nodes)
    : letters(nodes), finished(nodes), batch(nodes, dds::kNotFinished), last_period(nodes) {
  for (std::size_t i = 0; i < nodes; ++i) {
    letters[i].store('I', std::memory_order_relaxed);
    finished[i].store(dds::kNotFinished, std::memory_order_relaxed);
  }
}

void TreePublisher::NodeLetters::show(std::size_t node, engine::NodeStatus status) {
  letters[node].store(format::statusLetter(status), std::memory_order_relaxed);
}

void TreePublisher::NodeLetters::transition(std::size_t node, engine::NodeStatus to) {
  if (node >= letters.size()) return;
  const char letter = format::statusLetter(to);
  letters[node].store(letter, std::memory_order_relaxed);
  if (format::isCompleted(to)) finished[node].store(letter, std::memory_order_relaxed);
}

std::string TreePublisher::NodeLetters::status() const {
  std::string out(letters.size(), 'I');
  for (std::size_t i = 0; i < letters.size(); ++i) {
    out[i] = letters[i].load(std::memory_order_relaxed);
  }
  return out;
}

bool TreePublisher::NodeLetters::takeFinished(const std::string& status) {
  bool news = false;
  for (std::size_t i = 0; i < finished.size(); ++i) {
    const char f = finished[i].exchange(dds::kNotFinished, std::memory_order_relaxed);
    const bool now = f != dds::kNotFinished;
    if (now) {
      batch[i] = f;
      news |= !last_period[i] && status[i] != f;
    }
    last_period[i] = now;
  }
  return news;
}

std::string TreePublisher::NodeLetters::finishedIn(const std::string& status) const {
  std::string out(batch.size(), dds::kNotFinished);
  bool any = false;
  for (std::size_t i = 0; i < batch.size(); ++i) {
    // One the status shows anyway is not worth a flash.
    if (batch[i] != dds::kNotFinished && batch[i] != status[i]) {
      out[i] = batch[i];
      any = true;
    }
  }
  return any ? out : std::string();
}

void TreePublisher::NodeLetters::newBatch() {
  batch.assign(batch.size(), dds::kNotFinished);
}

// ---------------------------------------------------------------------------------------------
// InstanceWatch: one robot's instance of a ForEach body, under the body's node ids.

class TreePublisher::InstanceWatch final : public engine::ExecutionObserver {
 public:
  InstanceWatch(std::uint32_t foreach, const engine::Tree& instance,
                std::atomic<std::uint64_t>& transitions, engine::ExecutionObserver* next)
      : letters(instance.size()), foreach_(foreach), transitions_(transitions), next_(next) {
    for (std::uint32_t j = 0; j < instance.size(); ++j) letters.show(j, instance.status(j));
  }

  void onTicked(std::uint32_t node, engine::NodeStatus result) override {
    if (next_) next_->onTicked(node, result);
  }
  void onHalted(std::uint32_t node) override {
    if (next_) next_->onHalted(node);
  }
  void onTransition(std::uint32_t node, engine::NodeStatus from, engine::NodeStatus to) override {
    letters.transition(node - foreach_ - 1, to);
    transitions_.fetch_add(1, std::memory_order_release);
    if (next_) next_->onTransition(node, from, to);
  }
  // A `for each` inside the body: not published, but whoever watched before still sees it.
  engine::ExecutionObserver* onInstanceStarted(std::uint32_t foreach, std::string_view robot,
                                               const engine::Tree& instance) override {
    return next_ ? next_->onInstanceStarted(foreach, robot, instance) : nullptr;
  }
  void onInstanceStopped(std::uint32_t foreach, std::string_view robot) override {
    if (next_) next_->onInstanceStopped(foreach, robot);
  }

  NodeLetters letters;

 private:
  std::uint32_t foreach_;
  std::atomic<std::uint64_t>& transitions_;
  engine::ExecutionObserver* next_;
};

// ---------------------------------------------------------------------------------------------
// TreePublisher

TreePublisher::TreePublisher(dds::DdsParticipant& participant, const engine::Tree& tree,
                             engine::Clock& clock, engine::ExecutionObserver* next,
                             std::chrono::milliseconds period, std::chrono::milliseconds repeat)
    : writer_(participant),
      host_(tree.host()),
      tree_(tree),
      clock_(clock),
      next_(next),
      period_(period),
      repeat_(repeat),
      nodes_(tree.size()),
      started_(std::chrono::steady_clock::now()) {
  for (std::uint32_t i = 0; i < tree.size(); ++i) nodes_.show(i, tree.status(i));
  const engine::Blackboard& bb = tree.blackboard();
  values_.resize(bb.size());
  for (std::size_t s = 0; s < bb.size(); ++s) {
    const auto slot = static_cast<std::int32_t>(s);
    if (bb.type(slot).base == format::BaseType::Opaque) continue;
    slots_.push_back({slot, bb.type(slot), {}});
  }
  handed_.resize(slots_.size());
  thread_ = std::thread([this] { run(); });
}

TreePublisher::~TreePublisher() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  thread_.join();
  // What monitoring cost on the wire (the bench and docs/performance.md read this line).
  const dds::TrafficCounters sent = writer_.sent();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
  fmt::print(stderr, "canopy-agent[{}]: tree telemetry: {} samples, {} payload bytes in {:.1f} s\n",
             host_, sent.messages, sent.bytes, seconds);
}

void TreePublisher::onTicked(std::uint32_t node, engine::NodeStatus result) {
  // The root's tick ends the tree's tick: the blackboard is still until the next one.
  if (node == 0 && values_wanted_.load(std::memory_order_relaxed)) [[unlikely]]
    takeValues();
  if (next_) next_->onTicked(node, result);
}

void TreePublisher::onHalted(std::uint32_t node) {
  if (next_) next_->onHalted(node);
}

void TreePublisher::onTransition(std::uint32_t node, engine::NodeStatus from,
                                 engine::NodeStatus to) {
  nodes_.transition(node, to);
  transitions_.fetch_add(1, std::memory_order_release);
  if (next_) next_->onTransition(node, from, to);
}

engine::ExecutionObserver* TreePublisher::onInstanceStarted(std::uint32_t foreach,
                                                            std::string_view robot,
                                                            const engine::Tree& instance) {
  engine::ExecutionObserver* next =
      next_ ? next_->onInstanceStarted(foreach, robot, instance) : nullptr;
  auto watch = std::make_unique<InstanceWatch>(foreach, instance, transitions_, next);
  InstanceWatch* observer = watch.get();
  std::lock_guard lock(instances_mutex_);
  instances_[{foreach, std::string(robot)}] = std::move(watch);
  instances_changed_ = true;
  return observer;
}

void TreePublisher::onInstanceStopped(std::uint32_t foreach, std::string_view robot) {
  {
    std::lock_guard lock(instances_mutex_);
    instances_.erase({foreach, std::string(robot)});
    instances_changed_ = true;
  }
  if (next_) next_->onInstanceStopped(foreach, robot);
}

void TreePublisher::takeValues() {
  values_wanted_.store(false, std::memory_order_relaxed);
  const engine::Blackboard& bb = tree_.blackboard();
  bool changed = false;
  for (TrackedSlot& t : slots_) {
    if (!t.copy.empty() && holds(bb.raw(t.slot), t.type, t.copy)) continue;
    t.copy = bb.value(t.slot);
    changed = true;
  }
  if (!changed) return;
  std::lock_guard lock(values_mutex_);
  for (std::size_t k = 0; k < slots_.size(); ++k) {
    if (!(handed_[k] == slots_[k].copy)) handed_[k] = slots_[k].copy;
  }
  ++handed_version_;
}

bool TreePublisher::refreshValues() {
  std::vector<format::Value> values;
  {
    // Copied out, so the ticking thread never waits for the formatting.
    std::lock_guard lock(values_mutex_);
    if (handed_version_ == formatted_version_) return false;
    formatted_version_ = handed_version_;
    values = handed_;
  }
  bool changed = false;
  for (std::size_t k = 0; k < slots_.size(); ++k) {
    std::string text = format::formatValue(values[k]);
    std::string& shown = values_[static_cast<std::size_t>(slots_[k].slot)];
    if (text != shown) {
      shown = std::move(text);
      changed = true;
    }
  }
  return changed;
}

dds::TreeStatusSample TreePublisher::snapshot(bool fold, bool& news) {
  dds::TreeStatusSample s;
  s.host = host_;
  s.status = nodes_.status();
  if (fold) news |= nodes_.takeFinished(s.status);
  s.finished = nodes_.finishedIn(s.status);
  {
    std::lock_guard lock(instances_mutex_);
    news |= instances_changed_;
    instances_changed_ = false;
    for (auto& [key, watch] : instances_) {
      dds::TreeInstanceSample inst;
      inst.foreach_node = key.first;
      inst.robot = key.second;
      inst.status = watch->letters.status();
      if (fold) news |= watch->letters.takeFinished(inst.status);
      inst.finished = watch->letters.finishedIn(inst.status);
      s.instances.push_back(std::move(inst));
    }
  }
  news |= refreshValues();
  if (!slots_.empty() && formatted_version_ > 0) s.values = values_;
  news |= s.status != published_.status || s.instances != published_.instances;
  return s;
}

void TreePublisher::publish(dds::TreeStatusSample sample, std::uint64_t seen) {
  nodes_.newBatch();
  {
    std::lock_guard lock(instances_mutex_);
    for (auto& [key, watch] : instances_) watch->letters.newBatch();
  }
  sample.seq = ++seq_;
  sample.time_ns = clock_.now().count();
  sample.transitions = static_cast<std::uint32_t>(seen - published_transitions_);
  writer_.write(sample);
  published_transitions_ = seen;
  published_ = std::move(sample);
}

void TreePublisher::run() {
  auto last = std::chrono::steady_clock::now();
  bool news = false;
  publish(snapshot(false, news), transitions_.load(std::memory_order_acquire));
  std::unique_lock lock(mutex_);
  while (!wake_.wait_for(lock, period_, [this] { return stop_; })) {
    // The ticking thread copies the values at the end of its next tick; this period's sample
    // has the copies of the last one.
    values_wanted_.store(true, std::memory_order_relaxed);
    const std::uint64_t seen = transitions_.load(std::memory_order_acquire);
    const auto now = std::chrono::steady_clock::now();
    const bool due = now - last >= repeat_;
    news = false;
    // Finished nodes are folded every period, so a batch holds all since the last sample.
    dds::TreeStatusSample sample = snapshot(true, news);
    // Transitions that undid each other within the period (a condition re-checked every tick
    // goes IDLE -> SUCCESS -> IDLE, again and again) leave nothing new to say until the repeat
    // is due; their finishes ride along then.
    if (!news && !due) continue;
    lock.unlock();
    publish(std::move(sample), seen);
    last = now;
    lock.lock();
  }
  // The statuses the tree was left in (a halted tree is IDLE).
  lock.unlock();
  publish(snapshot(true, news), transitions_.load(std::memory_order_acquire));
}

}  // namespace canopy::agent
