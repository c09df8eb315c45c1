#pragma once

/// A channel's names (docs/protocol.md): the split names each channel once, after the host that
/// serves it and the call it cuts out, and every part derives its three DDS topics from that name
/// here: the compiler when it writes the bundle, the bundle reader when it checks the manifest,
/// the engine and the agent for a `for each` robot, the transport when it makes the topics.
///
///   channel  /r1/navigate          channelName("r1", "navigate")
///   topics   /r1/navigate/command  c_i: goals, client -> server
///            /r1/navigate/state    x_i: outputs, server -> client
///            /r1/navigate/status   r_i: Running | Success | Failure, server -> client
///
/// A channel served by every robot of a `for each` is `~/navigate` in the bundle; each robot's
/// instance uses robotChannelName: `/t7/navigate`.

#include <cstddef>
#include <string>
#include <string_view>

namespace canopy::format {

/// The tree telemetry topic (docs/monitor.md): each agent's node statuses, keyed by host.
inline constexpr const char* kTreeTelemetryTopic = "canopy/tree_status";

/// The longest topic name canopy emits: DDS allows 256 bytes, ROS 2 prefixes `rt/`.
inline constexpr std::size_t kMaxTopicLength = 252;

/// `/HOST/TOKEN`: the channel served by `host`.
std::string channelName(std::string_view host, std::string_view token);
/// `~/TOKEN`: the channel served by each robot of a `for each` (robotChannelName names it).
std::string eachRobotChannelName(std::string_view token);
/// A channel name of an open type's tree for robot `robot`: `~/go_to` -> `/t7/go_to`; names
/// without the leading `~` are returned unchanged.
std::string robotChannelName(std::string_view name, std::string_view robot);

struct ChannelTopics {
  std::string command;  ///< c_i
  std::string state;    ///< x_i
  std::string status;   ///< r_i
  friend bool operator==(const ChannelTopics&, const ChannelTopics&) = default;
};
/// The three topics of channel `channel`.
ChannelTopics channelTopics(std::string_view channel);

/// Why `token` cannot be one segment of a topic name (a robot's name, a channel's token): the
/// ROS 2 rules, letters, digits and single inner underscores, not starting with a digit. Empty
/// when it can.
std::string invalidTopicTokenReason(std::string_view token);

}  // namespace canopy::format
