#pragma once

/// The in-process transport: an action channel between two trees of one process, and a fleet of
/// them for the planner's `for each` (tests, the conformance and differential suites, and
/// simulations run in one process). It applies the same protocol rules as the DDS transport
/// (protocol.h), so a tree cannot tell the two apart.

#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "canopy/engine/clock.h"
#include "canopy/engine/remote_channel.h"
#include "canopy/engine/robot_directory.h"
#include "canopy/transport/protocol.h"

namespace canopy::transport {

using engine::ActionClientEndpoint;
using engine::ActionServerEndpoint;
using engine::ChannelDirectory;
using engine::ChannelFactory;
using engine::RobotDirectory;

/// What the network between a channel's two ends does to its messages (canopy test's loss
/// bursts, docs/testing.md): each message sent at `clock.now()` may be taken in `delay()` later
/// (0: at once). A reliable DDS writer repairs what a lossy link drops, so loss shows as delay,
/// never as a message gone; messages keep their order, as a reliable writer's do. Without a
/// link every message may be taken in at once.
struct ChannelLink {
  const engine::Clock* clock = nullptr;
  std::function<engine::Duration()> delay;
};

/// Two mutex-protected queues; both endpoints live as long as the channel. Goal ids on the
/// server side carry the client's session in their upper 32 bits, as on DDS; the first client's
/// session is 0, so its ids pass unchanged.
class InProcessActionChannel {
 public:
  explicit InProcessActionChannel(std::string name = "in-process");
  /// Puts the channel on `link` (both directions); its messages sent from now on are delayed.
  void setLink(ChannelLink link);
  /// When the first message held back by the link may be taken in; nullopt if none is held.
  std::optional<engine::Duration> nextArrival();
  ActionClientEndpoint& client() { return client_; }
  /// What the DDS client does when the server's liveliness lease expires: the client's
  /// outstanding goal (if any) gets ServerLost. Stands in for a robot process dying.
  void loseServer();
  /// What a planner process killed and started again does: the client endpoint forgets its
  /// goals and undelivered replies and takes a new session; its next Goal may be adopted by the
  /// server (ServerResync) when `resync`. The server side keeps running.
  void restartClient(bool resync = true);
  ActionServerEndpoint& server() { return server_; }
  /// What a robot process started again does (a power cycle): its server endpoint is new, so it
  /// has seen no goal and runs none; the goals the client sent meanwhile wait for it, as the
  /// client's latched command does on DDS.
  void restartServer();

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
    engine::Duration arrives{0};
  };
  struct QueuedReply {
    ReplyMessage message;
    engine::Duration arrives{0};
  };
  /// When a message sent now on the link may be taken in: never before `last`, the previous
  /// message of the same direction.
  engine::Duration arrival(engine::Duration& last) const;
  engine::Duration now() const { return link_.clock ? link_.clock->now() : engine::Duration{0}; }
  void deliverToClient(ReplyMessage message);
  void serverSend(ReplyMessage message);
  std::string name_;
  Queue to_server_, to_client_;
  ServerGoalFilter filter_;  // guarded by to_server_.mutex
  ServerResync resync_;      // the server's thread only
  ChannelLink link_;         // set before use, read by both ends
  std::deque<QueuedGoal> goals_;
  std::deque<QueuedReply> replies_;
  engine::Duration last_goal_arrival_{0};   // guarded by to_server_.mutex
  engine::Duration last_reply_arrival_{0};  // guarded by to_client_.mutex
  Client client_;
  Server server_;
};

/// For tests and simulations in one process: a RobotDirectory plus in-process channels. A
/// robot's tree takes its server endpoints from serverDirectory(robot) (channels are created
/// on first use, by either side), and the planner's ForEach gets the client ends through the
/// factory. join()/leave() change the robot's type's live set.
class InProcessFleet final : public ChannelFactory {
 public:
  InProcessFleet() = default;
  RobotDirectory& directory() { return directory_; }
  void join(std::string_view type, std::string_view robot) { directory_.robots(type).add(robot); }
  void leave(std::string_view type, std::string_view robot) {
    directory_.robots(type).remove(robot);
  }
  /// The in-process channel named `name`, created on first use.
  InProcessActionChannel& channel(const std::string& name);
  /// What a planner process started again does, on every channel (restartClient).
  void restartClients(bool resync = true);
  /// A ChannelDirectory with the server end of every channel in `names`.
  ChannelDirectory serverDirectory(const std::vector<std::string>& names);
  /// How many clients the factory has handed out (tests check instances were built).
  std::size_t clientsMade() const;

  std::unique_ptr<ActionClientEndpoint> makeClient(const std::string& name) override;

 private:
  mutable std::mutex mutex_;
  RobotDirectory directory_;
  std::map<std::string, std::unique_ptr<InProcessActionChannel>> channels_;
  std::size_t clients_made_ = 0;
};

}  // namespace canopy::transport
