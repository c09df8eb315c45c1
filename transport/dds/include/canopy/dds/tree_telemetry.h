#pragma once

/// Tree telemetry (docs/monitor.md): an agent's tree on the topic format::kTreeTelemetryTopic,
/// keyed by host, for `canopy monitor`. A sample is whole: the status of every node of the host's
/// tree after the transitions it folds together (one letter per node, format::statusLetter), the
/// same for each robot's instance of a `for each` body, and the value of every slot of the
/// blackboard, so a lost sample costs nothing that the next one does not say. The one exception
/// is `finished`, which is about the batch alone: the nodes that completed within it but whose
/// letter no longer shows it (a node that went RUNNING -> SUCCESS -> IDLE between two samples),
/// so the page can flash them; a lost sample loses its batch's flashes, nothing else.
/// Best-effort, volatile, keep-last 2 per host: the first traffic to drop under load, never
/// retransmitted. A writer repeats its last sample when nothing changed for a while
/// (agent/src/tree_publisher.h), so a reader counts a host that has gone silent as gone: Fast
/// DDS 2.9's liveliness cannot say which of a participant's peers died (see presence.cpp). Fast
/// DDS headers stay in src/.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "canopy/dds/participant.h"

namespace canopy::dds {

/// In `finished`: the node did not finish within the batch, or its status letter shows how.
inline constexpr char kNotFinished = '-';

/// One robot's instance of a ForEach node's body.
struct TreeInstanceSample {
  std::uint32_t foreach_node = 0;  ///< The ForEach node's index in the host's tree.
  std::string robot;
  /// One letter per node of the body: the host tree's nodes foreach_node + 1 onwards.
  std::string status;
  std::string finished;  ///< As TreeStatusSample::finished, over the body's nodes.
  friend bool operator==(const TreeInstanceSample&, const TreeInstanceSample&) = default;
};

struct TreeStatusSample {
  std::string host;
  std::uint64_t seq = 0;  ///< Batches the writer has sent, from 1.
  std::int64_t time_ns = 0;
  std::uint32_t transitions = 0;  ///< Transitions folded into this sample.
  std::string status;             ///< One letter per node, pre-order.
  /// Empty, or one character per node: the status letter (S or F) of a node that completed so
  /// within the batch while `status` shows something else, kNotFinished otherwise.
  std::string finished;
  std::vector<TreeInstanceSample> instances;  ///< Sorted by ForEach node, then robot.
  /// Empty, or one per blackboard slot in slot order: the value in the tree format's literal
  /// syntax (`(9.0, 5.0, 3.14)`, `"text"`, `[1, 2]`); empty for an opaque slot.
  std::vector<std::string> values;
};

class TreeTelemetryWriter {
 public:
  /// On `participant`, in its partition. Throws std::runtime_error when Fast DDS refuses (a
  /// secured participant whose permissions do not grant the topic).
  explicit TreeTelemetryWriter(DdsParticipant& participant);
  ~TreeTelemetryWriter();
  TreeTelemetryWriter(const TreeTelemetryWriter&) = delete;
  TreeTelemetryWriter& operator=(const TreeTelemetryWriter&) = delete;

  /// Thread-safe.
  void write(const TreeStatusSample& sample);
  /// Samples and serialized payload bytes written so far.
  TrafficCounters sent() const;
  int matchedReaders() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

class TreeTelemetryReader {
 public:
  using Callback = std::function<void(const TreeStatusSample&)>;
  /// In the participant's partition. `on_sample` runs on a Fast DDS thread, one at a time.
  TreeTelemetryReader(DdsParticipant& participant, Callback on_sample);
  ~TreeTelemetryReader();
  TreeTelemetryReader(const TreeTelemetryReader&) = delete;
  TreeTelemetryReader& operator=(const TreeTelemetryReader&) = delete;

  int matchedWriters() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace canopy::dds
