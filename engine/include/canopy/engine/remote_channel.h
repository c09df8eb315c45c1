#pragma once

/// The abstract link between an ActionClient leaf on one host and the ServerRoot that runs the
/// dual action on another (the paper's action client / action server, Algorithms 1 and 2).
///
/// Protocol, per goal (ids are chosen by the client, unique per client); docs/protocol.md is the
/// full description, shared by this in-process channel and the DDS transport (canopy::dds):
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
/// call the wake callback, so a tick loop reacts at once. The DDS transport implements the same
/// two interfaces; InProcessActionChannel connects two trees in one process (tests, simulation).

#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <set>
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

/// The server side's memory of goal ids, applied by every ActionServerEndpoint before a message
/// reaches the engine: duplicates are dropped, and a Cancel for a goal not seen yet is kept so the
/// goal is answered Canceled instead of started when it arrives (Nav2 issue 6426). Memory is
/// bounded: the newest `capacity` ids of each kind are remembered.
class ServerGoalFilter {
 public:
  enum class Verdict : std::uint8_t { Deliver, Drop, AnswerCanceled };
  explicit ServerGoalFilter(std::size_t capacity = 256) : capacity_(capacity) {}
  /// What to do with `message`; `reason` says why when it is not delivered.
  Verdict admit(const GoalMessage& message, std::string& reason);

 private:
  static void remember(std::set<std::uint64_t>& ids, std::deque<std::uint64_t>& order,
                       std::uint64_t id, std::size_t capacity);
  std::size_t capacity_;
  std::set<std::uint64_t> seen_, canceled_early_;
  std::deque<std::uint64_t> seen_order_, canceled_order_;
};

/// The session of a goal id as servers see it: its upper 32 bits (docs/protocol.md).
constexpr std::uint32_t goalSession(std::uint64_t wire_goal_id) {
  return static_cast<std::uint32_t>(wire_goal_id >> 32);
}

/// 64-bit FNV-1a over the types and contents of `values`: equal values, equal digest. The key of
/// a restarted client's resync.
std::uint64_t valuesDigest(const std::vector<Value>& values);

/// Planner restart resync, on the server side (docs/protocol.md, "Planner restart"). The server
/// endpoint remembers its current goal (the newest one the engine accepted), that goal's command
/// digest and its latest reply. The first Goal of a client session that allows resync
/// (`may_adopt`), from another session than the current goal's, whose command digest equals the
/// current goal's while that goal is ACCEPTED, RUNNING or SUCCEEDED, is *adopted*: it never
/// reaches the engine; it is answered with the current goal's latest reply and from then on
/// mirrors every reply of that goal, and a Cancel of it cancels that goal. The server's work is
/// neither restarted nor preempted by a planner that comes back.
class ServerResync {
 public:
  /// For a Goal the filter delivers: true if it is adopted, with `mirror` the reply to send for
  /// it now and `reason` the line to log; false: the engine gets it.
  bool adopt(const GoalMessage& goal, bool may_adopt, ReplyMessage& mirror, std::string& reason);
  /// A Cancel of an adopted id becomes a Cancel of the goal it mirrors.
  void translateCancel(GoalMessage& cancel) const;
  /// Every reply the engine sends; appends the copies to send for the ids that mirror its goal.
  void replied(const ReplyMessage& reply, std::vector<ReplyMessage>& mirrors);

 private:
  struct Current {
    std::uint64_t goal_id = 0;
    std::uint64_t digest = 0;
    ReplyMessage last;
  };
  static constexpr std::size_t kRemembered = 8;
  std::optional<Current> current_;
  std::deque<std::pair<std::uint64_t, std::uint64_t>> delivered_;  // goal id, digest
  std::deque<std::pair<std::uint64_t, std::uint64_t>> aliases_;    // adopted id, goal id
};

/// Writes a dropped message's reason to stderr, prefixed with the channel name.
void logDroppedMessage(std::string_view channel, std::string_view reason);
/// Writes a protocol event worth a line (a resync) to stderr, prefixed with the channel name.
void logChannelNote(std::string_view channel, std::string_view note);

/// Two mutex-protected queues; both endpoints live as long as the channel. Goal ids on the
/// server side carry the client's session in their upper 32 bits, as on DDS; the first client's
/// session is 0, so its ids pass unchanged.
class InProcessActionChannel {
 public:
  explicit InProcessActionChannel(std::string name = "in-process");
  ActionClientEndpoint& client() { return client_; }
  /// What the DDS client does when the server's liveliness lease expires: the client's
  /// outstanding goal (if any) gets ServerLost. Stands in for a robot process dying.
  void loseServer();
  /// What a planner process killed and started again does: the client endpoint forgets its
  /// goals and undelivered replies and takes a new session; its next Goal may be adopted by the
  /// server (ServerResync) when `resync`. The server side keeps running.
  void restartClient(bool resync = true);
  ActionServerEndpoint& server() { return server_; }

 private:
  class Client final : public ActionClientEndpoint {
   public:
    explicit Client(InProcessActionChannel& c) : c_(c) {}
    void send(GoalMessage message) override;
    bool poll(ReplyMessage& out) override;
    void setWakeCallback(std::function<void()> wake) override;

   private:
    friend class InProcessActionChannel;
    InProcessActionChannel& c_;
    // guarded by to_server_.mutex:
    std::optional<std::uint64_t> outstanding_;
    std::uint32_t session_ = 0;
    bool resync_next_ = true;  // the session's first Goal may be adopted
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
  struct QueuedGoal {
    GoalMessage message;
    bool may_adopt = false;
  };
  void deliverToClient(ReplyMessage message);
  void serverSend(ReplyMessage message);
  std::string name_;
  Queue to_server_, to_client_;
  ServerGoalFilter filter_;  // guarded by to_server_.mutex
  ServerResync resync_;      // the server's thread only
  std::deque<QueuedGoal> goals_;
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

}  // namespace canopy::engine
