#pragma once

/// The abstract link between an ActionClient leaf on one host and the ServerRoot that runs the
/// dual action on another (the paper's action client / action server, Algorithms 1 and 2).
///
/// Protocol, per goal (ids are chosen by the client, unique per client); docs/protocol.md is the
/// full description, shared by the in-process and the DDS transport (canopy/transport/):
///   client -> server  Goal{id, command values}    the client's command slots, in order
///   client -> server  Cancel{id}                  the client was halted
///   server -> client  Accepted{id} | Rejected{id}
///   server -> client  Running{id}                 once, when the subtree first returns RUNNING
///   server -> client  Succeeded | Failed | Canceled {id, state}   the server's state slots
///   server -> client  Skipped{id}                 the subtree returned SKIPPED (nothing ran)
///   endpoint -> client ServerLost{id}             the server's process stopped asserting
///   liveliness
/// A new goal preempts the server's current one (which ends Canceled). Messages of an old goal id
/// are ignored. A goal id seen twice runs once; a Cancel for a goal not seen yet is remembered, so
/// the goal never starts when it arrives later (it is answered Canceled).
///
/// Endpoints are polled from the ticking thread only; arrivals may happen on any thread and
/// call the wake callback, so a tick loop reacts at once. The transports implement the two
/// interfaces: canopy::dds between processes, transport::InProcessActionChannel between two trees
/// of one process (tests, simulation); the server side's rules both apply are in
/// canopy/transport/protocol.h.

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "canopy/engine/vocabulary.h"

namespace canopy::engine {

enum class GoalMessageKind : std::uint8_t { Goal, Cancel };
enum class ReplyKind : std::uint8_t {
  Accepted,
  Rejected,
  Running,
  Succeeded,
  Failed,
  Canceled,
  Skipped,  ///< the server's subtree returned SKIPPED: nothing ran, no state is written back
  ServerLost
};

struct GoalMessage {
  std::uint64_t goal_id = 0;
  GoalMessageKind kind = GoalMessageKind::Goal;
  std::vector<Value> command;
};

struct ReplyMessage {
  std::uint64_t goal_id = 0;
  ReplyKind kind = ReplyKind::Accepted;
  std::vector<Value> state;
};

class ActionClientEndpoint {
 public:
  virtual ~ActionClientEndpoint() = default;
  virtual void send(GoalMessage message) = 0;
  /// Takes the oldest pending reply; false when none.
  virtual bool poll(ReplyMessage& out) = 0;
  /// Called on whatever thread delivers a reply.
  virtual void setWakeCallback(std::function<void()> wake) = 0;
};

class ActionServerEndpoint {
 public:
  virtual ~ActionServerEndpoint() = default;
  virtual void send(ReplyMessage message) = 0;
  virtual bool poll(GoalMessage& out) = 0;
  virtual void setWakeCallback(std::function<void()> wake) = 0;
};

/// Where a tree being instantiated finds the endpoints its ChannelSpecs name.
class ChannelDirectory {
 public:
  void addClient(std::string name, ActionClientEndpoint& endpoint);
  void addServer(std::string name, ActionServerEndpoint& endpoint);
  ActionClientEndpoint* client(std::string_view name) const;
  ActionServerEndpoint* server(std::string_view name) const;

 private:
  std::map<std::string, ActionClientEndpoint*, std::less<>> clients_;
  std::map<std::string, ActionServerEndpoint*, std::less<>> servers_;
};

}  // namespace canopy::engine
