#pragma once

/// canopy's action channels over Fast DDS (docs/protocol.md). One DdsParticipant per agent
/// process owns the DomainParticipant; it makes the ActionClientEndpoint / ActionServerEndpoint
/// the engine polls. Fast DDS headers stay in src/: including this header costs nothing.

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "canopy/dds/network_profile.h"
#include "canopy/engine/remote_channel.h"

namespace eprosima::fastdds::dds {
class DomainParticipant;
}

namespace canopy::dds {

enum class Transport : std::uint8_t { UdpV4, SharedMemory };

/// DDS Security (docs/security.md): the builtin PKI-DH authentication, Access-Permissions
/// access control and AES-GCM-GMAC cryptography with these files. All empty: no security.
struct ParticipantSecurity {
  std::string identity_ca;  ///< The fleet CA's certificate (also the permissions CA).
  std::string identity_certificate;
  std::string private_key;
  std::string identity_crl;  ///< Empty: none.
  std::string governance;    ///< S/MIME signed.
  std::string permissions;   ///< S/MIME signed.
  /// Who signed governance and permissions; empty: `identity_ca` (canopy's fleets use one CA).
  std::string permissions_ca;
  bool enabled() const { return !identity_ca.empty(); }
};

struct ParticipantOptions {
  /// 0..232: Fast DDS 2.9 exits inside create_participant above that.
  std::uint32_t domain_id = 0;
  /// Publisher and subscriber partition; only equal partitions match. Empty: the default one.
  std::string partition;
  Transport transport = Transport::UdpV4;
  /// How long a server's writers may stay silent before its clients count it as dead.
  std::chrono::milliseconds liveliness_lease{1000};
  /// "ip:port" of a `fastdds discovery` server (id 0 prefix); empty: multicast discovery.
  std::string discovery_server;
  /// The participant's name, seen by discovery tools.
  std::string name = "canopy";
  /// How long a server holds an ACCEPTED or RUNNING status and a state sample before writing
  /// it: what an engine sends within one tick (ACCEPTED, then RUNNING or the result) then costs
  /// one sample, and a result is the first sample on the wire. A result (SUCCEEDED, FAILED,
  /// CANCELED, REJECTED) is never held. 0 writes everything at once.
  std::chrono::microseconds status_coalescing{2000};
  /// The participant's certificates and permissions; see ParticipantSecurity.
  ParticipantSecurity security;
  /// Messages this participant drops on sending (UDPv4 only): a lossy network for tests.
  NetworkProfile network;
};

/// Client-side options of one channel.
struct ClientOptions {
  /// The upper 32 bits of every wire goal id, so that two clients (or a restarted planner) never
  /// reuse an id the server remembers. 0: a random value.
  std::uint32_t session = 0;
  /// Planner restart resync (docs/protocol.md): the first goal this client sends may be adopted
  /// by a server that runs (or has just succeeded in) a goal with the same command values from
  /// another session, instead of restarting that work. On by default: a client's session is new
  /// in every process, so only a restarted planner's first goal can match another session's.
  bool resync = true;
};

/// What both ends of a channel agree on when they come from the same compilation: the bundle's
/// 64-bit digest and the types of the channel's command and state fields, in order (from the
/// bundle manifest). With `bundle_digest` 0 (the default) an endpoint checks nothing. Otherwise
/// it stamps the digest on every sample it writes and drops, with a logged reason, every sample
/// of another digest and every value list of the wrong arity or types (docs/protocol.md,
/// "Contracts").
struct ChannelContract {
  std::uint64_t bundle_digest = 0;
  std::vector<format::ValueType> command;
  std::vector<format::ValueType> state;
};

class DdsActionClient;
class DdsActionServer;

class DdsParticipant {
 public:
  /// Throws std::runtime_error if Fast DDS refuses the participant.
  explicit DdsParticipant(ParticipantOptions options);
  ~DdsParticipant();
  DdsParticipant(const DdsParticipant&) = delete;
  DdsParticipant& operator=(const DdsParticipant&) = delete;

  /// Endpoints for the channel named `channel` (the bundle manifest's topic prefix, e.g.
  /// "/robot1/navigate"); they must be destroyed before the participant.
  std::unique_ptr<DdsActionClient> makeClient(const std::string& channel,
                                              ClientOptions options = {},
                                              ChannelContract contract = {});
  std::unique_ptr<DdsActionServer> makeServer(const std::string& channel,
                                              ChannelContract contract = {});

  const ParticipantOptions& options() const { return options_; }
  /// From now on the participant drops `percent` of the messages it sends (a loss burst; 0 ends
  /// it). Only with NetworkProfile::bursts; throws std::runtime_error otherwise. Any thread.
  void setBurstLoss(std::uint8_t percent);
  std::uint32_t domain() const { return options_.domain_id; }
  /// The Fast DDS participant, for code that adds entities of its own (their own publisher and
  /// subscriber, their own types); it must delete them before this object goes.
  eprosima::fastdds::dds::DomainParticipant* native() const;
  struct Impl;

 private:
  ParticipantOptions options_;
  std::unique_ptr<Impl> impl_;
};

/// Traffic an endpoint has written, for the benchmark and the per-tick-traffic tests.
struct TrafficCounters {
  std::uint64_t messages = 0;
  std::uint64_t bytes = 0;  ///< Serialized payload bytes, without RTPS headers.
};

class DdsActionClient final : public engine::ActionClientEndpoint {
 public:
  ~DdsActionClient() override;
  void send(engine::GoalMessage message) override;
  bool poll(engine::ReplyMessage& out) override;
  void setWakeCallback(std::function<void()> wake) override;
  /// Blocks until the server's command reader and status writer are both matched.
  bool waitForServer(std::chrono::milliseconds timeout);
  TrafficCounters sent() const;
  struct Impl;
  explicit DdsActionClient(std::unique_ptr<Impl> impl);

 private:
  std::unique_ptr<Impl> impl_;
};

class DdsActionServer final : public engine::ActionServerEndpoint {
 public:
  ~DdsActionServer() override;
  void send(engine::ReplyMessage message) override;
  bool poll(engine::GoalMessage& out) override;
  void setWakeCallback(std::function<void()> wake) override;
  /// Blocks until a client's command writer and status reader are both matched.
  bool waitForClient(std::chrono::milliseconds timeout);
  TrafficCounters sent() const;
  struct Impl;
  explicit DdsActionServer(std::unique_ptr<Impl> impl);

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace canopy::dds
