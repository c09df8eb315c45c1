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

void TreePublisher::publish(std::uint32_t transitions) {
  dds::TreeStatusSample sample;
  sample.host = host_;
  sample.seq = ++seq_;
  sample.time_ns = clock_.now().count();
  sample.transitions = transitions;
  sample.status.resize(status_.size());
  for (std::size_t i = 0; i < status_.size(); ++i) {
    sample.status[i] = status_[i].load(std::memory_order_relaxed);
  }
  writer_.write(sample);
}

void TreePublisher::run() {
  auto last = std::chrono::steady_clock::now();
  publish(0);
  std::unique_lock lock(mutex_);
  while (!wake_.wait_for(lock, period_, [this] { return stop_; })) {
    const std::uint64_t seen = transitions_.load(std::memory_order_acquire);
    const auto now = std::chrono::steady_clock::now();
    if (seen == published_transitions_ && now - last < repeat_) continue;
    lock.unlock();
    publish(static_cast<std::uint32_t>(seen - published_transitions_));
    published_transitions_ = seen;
    last = now;
    lock.lock();
  }
  // The statuses the tree was left in (a halted tree is IDLE).
  lock.unlock();
  publish(static_cast<std::uint32_t>(transitions_.load() - published_transitions_));
}

}  // namespace canopy::agent
