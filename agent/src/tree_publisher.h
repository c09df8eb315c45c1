#pragma once

/// `canopy-agent --publish-tree` (docs/monitor.md): the host's node statuses on the tree
/// telemetry topic (dds/tree_telemetry.h) for `canopy monitor`. It watches the tree as its
/// ExecutionObserver: a transition is one relaxed store into the node's status byte, on the
/// ticking thread, with no lock and no allocation. Its own thread publishes every node's status
/// when it differs from the last sample's, at most once per `period` (10 times a second by
/// default), however fast the tree ticks; when nothing changed it repeats the last
/// sample every `repeat`, so a monitor that joins late or lost a sample catches up, and one that
/// hears nothing for a few repeats knows the host has gone. ForEach instances are not
/// published (the engine reports transitions of the host's own tree only). Observers of the
/// tree that were there first (the console view) keep theirs through `next`.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "canopy/dds/tree_telemetry.h"
#include "canopy/engine/tree.h"

namespace canopy::agent {

class TreePublisher final : public engine::ExecutionObserver {
 public:
  /// Throws std::runtime_error when the writer cannot be made (see TreeTelemetryWriter).
  TreePublisher(dds::DdsParticipant& participant, const engine::Tree& tree, engine::Clock& clock,
                engine::ExecutionObserver* next,
                std::chrono::milliseconds period = std::chrono::milliseconds(100),
                std::chrono::milliseconds repeat = std::chrono::milliseconds(1000));
  /// Publishes the final statuses and logs what it sent to stderr.
  ~TreePublisher() override;
  TreePublisher(const TreePublisher&) = delete;
  TreePublisher& operator=(const TreePublisher&) = delete;

  void onTicked(std::uint32_t node, engine::NodeStatus result) override;
  void onHalted(std::uint32_t node) override;
  void onTransition(std::uint32_t node, engine::NodeStatus from, engine::NodeStatus to) override;

  /// Samples and payload bytes published so far.
  dds::TrafficCounters sent() const { return writer_.sent(); }

 private:
  void run();
  /// Every node's status letter now.
  std::string snapshot() const;
  /// Writes `status`; `seen` is the transition count it includes.
  void publish(std::string status, std::uint64_t seen);

  dds::TreeTelemetryWriter writer_;
  std::string host_;
  engine::Clock& clock_;
  engine::ExecutionObserver* next_;
  std::chrono::milliseconds period_;
  std::chrono::milliseconds repeat_;
  std::vector<std::atomic<char>> status_;
  std::chrono::steady_clock::time_point started_;
  std::atomic<std::uint64_t> transitions_{0};
  std::uint64_t published_transitions_ = 0;
  std::string published_;  ///< The last status written.
  std::uint64_t seq_ = 0;
  std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;  ///< Guarded by mutex_.
  std::thread thread_;
};

}  // namespace canopy::agent
