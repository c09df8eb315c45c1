#pragma once

/// A lossy network for a participant, for tests and measurements (docs/protocol.md, "Lossy
/// networks"): Fast DDS 2.9's test UDPv4 transport drops the given share of the messages this
/// participant sends. `loss` (and a burst's) drops each message independently, from a draw
/// seeded by the participant's name and domain, so a participant's draws repeat; the kinds'
/// shares are Fast DDS's own counters, which drop `p` of every 100 of that kind, evenly spread.
/// `canopy-agent --network-profile loss=10%` sets it (agent_options.h reads the spec).

#include <cstdint>

namespace canopy::dds {

struct NetworkProfile {
  std::uint8_t loss = 0;       ///< Percent of the messages (datagrams), each drawn alone.
  std::uint8_t data = 0;       ///< Percent of DATA submessages: samples and discovery.
  std::uint8_t data_frag = 0;  ///< Of DATA_FRAG submessages.
  std::uint8_t heartbeat = 0;  ///< Of HEARTBEATs.
  std::uint8_t acknack = 0;    ///< Of ACKNACKs.
  std::uint8_t gap = 0;        ///< Of GAPs.
  /// Loss bursts may be set while the participant runs (DdsParticipant::setBurstLoss; `canopy
  /// sim` scenarios' `network` events): the test transport then carries every message, and
  /// each is dropped with the burst's share, independently of `loss` (kept with both).
  bool bursts = false;

  bool lossy() const { return (loss | data | data_frag | heartbeat | acknack | gap) != 0; }
  /// Whether the participant needs the test transport.
  bool testTransport() const { return lossy() || bursts; }
};

}  // namespace canopy::dds
