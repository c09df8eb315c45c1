#include "tree_publisher.h"

#include <fmt/format.h>

#include <cstdio>
#include <string>

namespace canopy::agent {

TreePublisher::TreePublisher(dds::DdsParticipant& participant, const engine::Tree& tree,
                             engine::Clock& clock, engine::ExecutionObserver* next,
                             std::chrono::milliseconds period, std::chrono::milliseconds repeat)
    : writer_(participant),
      host_(tree.host()),
      clock_(clock),
      next_(next),
      period_(period),
      repeat_(repeat),
      status_(tree.size()),
      started_(std::chrono::steady_clock::now()) {
  for (std::uint32_t i = 0; i < tree.size(); ++i) {
    status_[i].store(format::statusLetter(tree.status(i)), std::memory_order_relaxed);
  }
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
  if (next_) next_->onTicked(node, result);
}

void TreePublisher::onHalted(std::uint32_t node) {
  if (next_) next_->onHalted(node);
}

void TreePublisher::onTransition(std::uint32_t node, engine::NodeStatus from,
                                 engine::NodeStatus to) {
  if (node < status_.size()) {
    status_[node].store(format::statusLetter(to), std::memory_order_relaxed);
    transitions_.fetch_add(1, std::memory_order_release);
  }
  if (next_) next_->onTransition(node, from, to);
}

std::string TreePublisher::snapshot() const {
  std::string status(status_.size(), 'I');
  for (std::size_t i = 0; i < status_.size(); ++i) {
    status[i] = status_[i].load(std::memory_order_relaxed);
  }
  return status;
}

void TreePublisher::publish(std::string status, std::uint64_t seen) {
  dds::TreeStatusSample sample;
  sample.host = host_;
  sample.seq = ++seq_;
  sample.time_ns = clock_.now().count();
  sample.transitions = static_cast<std::uint32_t>(seen - published_transitions_);
  sample.status = std::move(status);
  writer_.write(sample);
  published_transitions_ = seen;
  published_ = sample.status;
}

void TreePublisher::run() {
  auto last = std::chrono::steady_clock::now();
  publish(snapshot(), transitions_.load(std::memory_order_acquire));
  std::unique_lock lock(mutex_);
  while (!wake_.wait_for(lock, period_, [this] { return stop_; })) {
    const std::uint64_t seen = transitions_.load(std::memory_order_acquire);
    const auto now = std::chrono::steady_clock::now();
    const bool due = now - last >= repeat_;
    if (seen == published_transitions_ && !due) continue;
    std::string status = snapshot();
    // Transitions that undid each other within the period (a condition re-checked every tick
    // goes IDLE -> SUCCESS -> IDLE) leave nothing new to say until the repeat is due.
    if (status == published_ && !due) continue;
    lock.unlock();
    publish(std::move(status), seen);
    last = now;
    lock.lock();
  }
  // The statuses the tree was left in (a halted tree is IDLE).
  lock.unlock();
  publish(snapshot(), transitions_.load(std::memory_order_acquire));
}

}  // namespace canopy::agent
