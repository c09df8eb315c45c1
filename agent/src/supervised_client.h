#pragma once

// A planner's client endpoint watched through presence. Fast DDS 2.9 reports a killed server's
// writers lost only after the participant lease when the reader's participant has other live
// peers (eProsima/Fast-DDS#4373), so the channel's own ServerLost can come 20 s late. The agent
// sees the robot's presence go within the lease instead, and serverLeft() then fails the goal
// that was outstanding on it exactly as the transport would: a ServerLost reply. A goal sent
// after that waits, RUNNING, until a server accepts it (Algorithm 1).

#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <string>

#include "canopy/engine/remote_channel.h"

namespace canopy::agent {

class SupervisedClient final : public engine::ActionClientEndpoint {
 public:
  SupervisedClient(engine::ActionClientEndpoint& inner, std::string server_host)
      : inner_(inner), server_host_(std::move(server_host)) {}

  void send(engine::GoalMessage message) override;
  bool poll(engine::ReplyMessage& out) override;
  void setWakeCallback(std::function<void()> wake) override;

  const std::string& serverHost() const { return server_host_; }
  /// The server's host left (any thread): its outstanding goal fails.
  void serverLeft();

 private:
  engine::ActionClientEndpoint& inner_;
  std::string server_host_;
  std::mutex mutex_;
  std::optional<std::uint64_t> outstanding_;  // guarded by mutex_, like the two below
  std::deque<engine::ReplyMessage> injected_;
  std::function<void()> wake_;
};

}  // namespace canopy::agent
