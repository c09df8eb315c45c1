#pragma once

/// A lossy network for a participant, for tests and measurements (docs/protocol.md, "Lossy
/// networks"): Fast DDS 2.9's test UDPv4 transport drops the given share of the messages this
/// participant sends. Its drops are not random: a counter per kind drops `p` of every 100
/// messages, evenly spread, so a run is repeatable and there is no seed. `canopy-agent
/// --network-profile loss=10%` sets it (agent_options.h reads the spec).

#include <cstdint>

namespace canopy::dds {

struct NetworkProfile {
  std::uint8_t loss = 0;       ///< Percent of every message (datagram), of any kind.
  std::uint8_t data = 0;       ///< Percent of DATA submessages: samples and discovery.
  std::uint8_t data_frag = 0;  ///< Of DATA_FRAG submessages.
  std::uint8_t heartbeat = 0;  ///< Of HEARTBEATs.
  std::uint8_t acknack = 0;    ///< Of ACKNACKs.
  std::uint8_t gap = 0;        ///< Of GAPs.
  /// Loss bursts may be set while the participant runs (DdsParticipant::setBurstLoss; `canopy
  /// sim` scenarios' `network` events): the test transport then carries every message, with a
  /// filter that drops that share of all of them, spread as evenly as the counters above.
  bool bursts = false;

  bool lossy() const { return (loss | data | data_frag | heartbeat | acknack | gap) != 0; }
  /// Whether the participant needs the test transport.
  bool testTransport() const { return lossy() || bursts; }
};

}  // namespace canopy::dds
