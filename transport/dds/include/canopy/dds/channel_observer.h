#pragma once

/// Reads a fleet's action channels without taking part (`canopy monitor`, docs/monitor.md): for
/// each channel, a reader of its command, state and status topics (docs/protocol.md) and no
/// writer, so nothing it does reaches the fleet. Its readers are best-effort and volatile: the
/// endpoints' reliable writers keep nothing for it and wait for no acknowledgement from it, so a
/// stalled monitor cannot slow a channel; the price is that a monitor that starts late sees a
/// channel's command only from the next one on. Fast DDS headers stay in src/.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "canopy/dds/participant.h"
#include "canopy/format/value.h"

namespace canopy::dds {

struct ChannelSample {
  enum class Topic : std::uint8_t { Command, State, Status };
  std::string channel;  ///< "/r1/navigate".
  Topic topic = Topic::Command;
  std::uint64_t goal_id = 0;
  std::uint64_t bundle_digest = 0;
  /// Command: 0 START, 1 CANCEL; status: the wire status (0 ACCEPTED, 1 REJECTED, 2 RUNNING,
  /// 3 SUCCEEDED, 4 FAILED, 5 CANCELED, 6 SKIPPED); state: 0.
  std::uint8_t kind = 0;
  std::vector<format::Value> values;  ///< Command inputs, state values, a result's state.
  std::string malformed;              ///< Why the values did not decode; empty when they did.
};

/// "START", "CANCEL"; "ACCEPTED" ... "SKIPPED"; "" for a state sample.
std::string channelSampleKind(const ChannelSample& sample);

class ChannelObserver {
 public:
  using Callback = std::function<void(const ChannelSample&)>;
  /// Readers for each of `channels` in the participant's partition. `on_sample` runs on Fast
  /// DDS threads, one call at a time. Throws std::runtime_error when Fast DDS refuses.
  ChannelObserver(DdsParticipant& participant, const std::vector<std::string>& channels,
                  Callback on_sample);
  ~ChannelObserver();
  ChannelObserver(const ChannelObserver&) = delete;
  ChannelObserver& operator=(const ChannelObserver&) = delete;

  /// Writers matched over all its readers.
  int matchedWriters() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace canopy::dds
