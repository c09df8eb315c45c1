#pragma once

/// The abstract link between an ActionClient leaf on one host and the ServerRoot that runs the
/// dual action on another (the paper's action client / action server, Algorithms 1 and 2).
///
/// Protocol, per goal (ids are chosen by the client, unique per client):
///   client -> server  Goal{id, command values}    the client's command slots, in order
///   client -> server  Cancel{id}                  the client was halted
///   server -> client  Accepted{id} | Rejected{id}
///   server -> client  Succeeded{id, state} | Failed{id, state}   the server's state slots
/// A new goal preempts the server's current one. Messages of an old goal id are ignored.
///
/// Endpoints are polled from the ticking thread only; arrivals may happen on any thread and
/// call the wake callback, so a tick loop reacts at once. The DDS transport implements the same
/// two interfaces; InProcessActionChannel connects two trees in one process (tests, simulation).

#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "canopy/runtime/value.h"

namespace canopy::runtime {

enum class GoalMessageKind : std::uint8_t { Goal, Cancel };
enum class ReplyKind : std::uint8_t { Accepted, Rejected, Succeeded, Failed };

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

/// Two mutex-protected queues; both endpoints live as long as the channel.
class InProcessActionChannel {
 public:
  InProcessActionChannel();
  ActionClientEndpoint& client() { return client_; }
  ActionServerEndpoint& server() { return server_; }

 private:
  class Client final : public ActionClientEndpoint {
   public:
    explicit Client(InProcessActionChannel& c) : c_(c) {}
    void send(GoalMessage message) override;
    bool poll(ReplyMessage& out) override;
    void setWakeCallback(std::function<void()> wake) override;

   private:
    InProcessActionChannel& c_;
  };
  class Server final : public ActionServerEndpoint {
   public:
    explicit Server(InProcessActionChannel& c) : c_(c) {}
    void send(ReplyMessage message) override;
    bool poll(GoalMessage& out) override;
    void setWakeCallback(std::function<void()> wake) override;

   private:
    InProcessActionChannel& c_;
  };
  struct Queue {
    std::mutex mutex;
    std::function<void()> wake;
  };
  Queue to_server_, to_client_;
  std::deque<GoalMessage> goals_;
  std::deque<ReplyMessage> replies_;
  Client client_;
  Server server_;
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

}  // namespace canopy::runtime
