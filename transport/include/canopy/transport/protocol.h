#pragma once

/// The action protocol's rules that every transport applies on the server side before a message
/// reaches the engine (docs/protocol.md): duplicate and early-cancel filtering, goal sessions,
/// the resync of a restarted planner, and the one way dropped messages are reported. The
/// in-process channel (in_process.h) and the DDS endpoints (canopy::dds) both use them, so the
/// two transports speak one state machine.

#include <cstdint>
#include <deque>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "canopy/engine/remote_channel.h"

namespace canopy::transport {

using engine::GoalMessage;
using engine::GoalMessageKind;
using engine::ReplyKind;
using engine::ReplyMessage;
using format::Duration;
using format::Pose2D;
using format::Value;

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

}  // namespace canopy::transport
