#pragma once

/// `canopy-agent --publish-tree` (docs/monitor.md): the host's tree on the tree telemetry topic
/// (dds/tree_telemetry.h) for `canopy monitor` — every node's status, the nodes that finished
/// unseen since the last sample, each robot's instance of a `for each` body, and the values of
/// the blackboard's slots.
///
/// It watches the tree as its ExecutionObserver, on the ticking thread: a transition is two
/// relaxed stores at most (the node's status byte, and its finished byte when it completed) and
/// one atomic increment, with no lock and no allocation; a ForEach instance is watched by an
/// observer of its own, made when the robot joins (ExecutionObserver::onInstanceStarted). The
/// blackboard is not thread-safe, so its values are read on the ticking thread too, at the end of
/// a tick and only when the publishing thread asked for them (once per period): each non-opaque
/// slot is compared with the copy last taken, in place, and copied (allocating) only when it
/// changed. The publishing thread formats the copies (format's literal syntax) and publishes when
/// a status, a value or the instances changed, or a node finished that had not in the period
/// before, at most once per `period` (10 times a second by default), however fast the tree
/// ticks; when nothing changed it repeats the last sample every `repeat`, so a monitor that
/// joins late or lost a sample catches up, and one that hears nothing for a few repeats knows
/// the host has gone. A node that finishes in every period (a condition a reactive node
/// re-checks each tick) is news once; after that it rides along in the samples that go anyway.
/// Nested ForEach instances (a `for each` inside a `for each` body) are not published. Observers
/// of the tree that were there first (the console view) keep theirs through `next`.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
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
  engine::ExecutionObserver* onInstanceStarted(std::uint32_t foreach, std::string_view robot,
                                               const engine::Tree& instance) override;
  void onInstanceStopped(std::uint32_t foreach, std::string_view robot) override;

  /// Samples and payload bytes published so far.
  dds::TrafficCounters sent() const { return writer_.sent(); }

  /// The status letters of some nodes: written on the ticking thread, read on the publishing one.
  struct NodeLetters {
    explicit NodeLetters(std::size_t nodes);
    /// Sets a status without calling it a finish (what the tree was in when watching began).
    void show(std::size_t node, engine::NodeStatus status);
    /// Ticking thread.
    void transition(std::size_t node, engine::NodeStatus to);
    /// Publishing thread: the statuses now.
    std::string status() const;
    /// Publishing thread, once per period: folds the period's finished nodes into the batch;
    /// true when one finished that had not in the period before and `status` does not show it.
    bool takeFinished(const std::string& status);
    /// Publishing thread: the batch's finished letters against `status` (empty when none).
    std::string finishedIn(const std::string& status) const;
    /// Publishing thread, once the batch is published.
    void newBatch();

    std::vector<std::atomic<char>> letters;
    std::vector<std::atomic<char>> finished;  ///< S or F since taken; kNotFinished otherwise.
    std::string batch;                        ///< Publishing thread: finished in this batch.
    std::vector<bool> last_period;            ///< Publishing thread: finished last period.
  };

 private:
  class InstanceWatch;
  struct TrackedSlot {
    std::int32_t slot;
    format::ValueType type;
    format::Value copy;  ///< Ticking thread: the value when last taken.
  };

  void run();
  /// Ticking thread: copies the slots whose values changed since taken last.
  void takeValues();
  /// Publishing thread: formats the values the ticking thread handed over, if new.
  bool refreshValues();
  /// Publishing thread: the sample as things are now. `fold`: a period's end (finished nodes
  /// are folded into the batch); sets `news` when something changed that is worth a sample.
  /// Starts no new batch: publish() does.
  dds::TreeStatusSample snapshot(bool fold, bool& news);
  /// Writes `sample` (`seen`: the transition count it includes) and starts the next batch.
  void publish(dds::TreeStatusSample sample, std::uint64_t seen);

  dds::TreeTelemetryWriter writer_;
  std::string host_;
  const engine::Tree& tree_;
  engine::Clock& clock_;
  engine::ExecutionObserver* next_;
  std::chrono::milliseconds period_;
  std::chrono::milliseconds repeat_;
  NodeLetters nodes_;
  std::chrono::steady_clock::time_point started_;
  std::atomic<std::uint64_t> transitions_{0};
  std::uint64_t published_transitions_ = 0;
  dds::TreeStatusSample published_;  ///< The last sample written.
  std::uint64_t seq_ = 0;

  /// Instances by (ForEach node, robot); made and dropped on the ticking thread when the robot
  /// set changes, read by the publishing thread, both under instances_mutex_.
  std::mutex instances_mutex_;
  std::map<std::pair<std::uint32_t, std::string>, std::unique_ptr<InstanceWatch>> instances_;
  bool instances_changed_ = false;  ///< Guarded by instances_mutex_.

  std::vector<TrackedSlot> slots_;  ///< The non-opaque slots; copies owned by the ticking thread.
  std::atomic<bool> values_wanted_{true};
  /// The values handed over (by slot index of slots_), guarded by values_mutex_.
  std::mutex values_mutex_;
  std::vector<format::Value> handed_;
  std::uint64_t handed_version_ = 0;
  std::uint64_t formatted_version_ = 0;  ///< Publishing thread.
  std::vector<std::string> values_;      ///< Publishing thread: one per blackboard slot.

  std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_ = false;  ///< Guarded by mutex_.
  std::thread thread_;
};

}  // namespace canopy::agent
