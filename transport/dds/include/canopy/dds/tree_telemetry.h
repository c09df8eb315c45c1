#pragma once

/// Tree telemetry (docs/monitor.md): an agent's node statuses on the topic
/// format::kTreeTelemetryTopic, keyed by host, for `canopy monitor`. A sample is the status of
/// every node of the host's tree after the transitions it folds together (one letter per node,
/// format::statusLetter), so a lost sample costs nothing: the next one says it all. Best-effort,
/// volatile, keep-last 2 per host: the first traffic to drop under load, never retransmitted.
/// A writer repeats its last sample when nothing changed for a while (agent/src/tree_publisher.h),
/// so a reader counts a host that has gone silent as gone: Fast DDS 2.9's liveliness cannot say
/// which of a participant's peers died (see presence.cpp). Fast DDS headers stay in src/.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "canopy/dds/participant.h"

namespace canopy::dds {

struct TreeStatusSample {
  std::string host;
  std::uint64_t seq = 0;  ///< Batches the writer has sent, from 1.
  std::int64_t time_ns = 0;
  std::uint32_t transitions = 0;  ///< Transitions folded into this sample.
  std::string status;             ///< One letter per node, pre-order.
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
