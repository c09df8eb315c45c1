#include "canopy/transport/protocol.h"

#include <fmt/format.h>

#include <iostream>
#include <type_traits>
#include <utility>
#include <variant>

namespace canopy::transport {

void ServerGoalFilter::remember(std::set<std::uint64_t>& ids, std::deque<std::uint64_t>& order,
                                std::uint64_t id, std::size_t capacity) {
  if (!ids.insert(id).second) return;
  order.push_back(id);
  if (order.size() > capacity) {
    ids.erase(order.front());
    order.pop_front();
  }
}

ServerGoalFilter::Verdict ServerGoalFilter::admit(const GoalMessage& message, std::string& reason) {
  const std::uint64_t id = message.goal_id;
  if (message.kind == GoalMessageKind::Cancel) {
    if (seen_.contains(id)) return Verdict::Deliver;
    remember(canceled_early_, canceled_order_, id, capacity_);
    reason = fmt::format("cancel for goal {} that has not arrived; remembered", id);
    return Verdict::Drop;
  }
  if (seen_.contains(id)) {
    reason = fmt::format("goal {} arrived again; it runs once", id);
    return Verdict::Drop;
  }
  remember(seen_, seen_order_, id, capacity_);
  if (canceled_early_.contains(id)) {
    reason = fmt::format("goal {} was canceled before it arrived; not started", id);
    return Verdict::AnswerCanceled;
  }
  return Verdict::Deliver;
}

namespace {

struct Fnv1a {
  std::uint64_t h = 14695981039346656037ull;
  void bytes(const void* data, std::size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) {
      h ^= p[i];
      h *= 1099511628211ull;
    }
  }
  template <class T>
  void pod(const T& v) {
    bytes(&v, sizeof v);
  }
  void element(bool v) { pod(static_cast<std::uint8_t>(v)); }
  void element(std::int64_t v) { pod(v); }
  void element(double v) { pod(v); }
  void element(Duration v) { pod(static_cast<std::int64_t>(v.count())); }
  void element(const Pose2D& v) {
    pod(v.x);
    pod(v.y);
    pod(v.yaw);
  }
  void element(const std::string& v) {
    pod(static_cast<std::uint64_t>(v.size()));
    bytes(v.data(), v.size());
  }
};

}  // namespace

std::uint64_t valuesDigest(const std::vector<Value>& values) {
  Fnv1a f;
  f.pod(static_cast<std::uint64_t>(values.size()));
  for (const Value& v : values) {
    f.pod(static_cast<std::uint8_t>(v.storage().index()));
    std::visit(
        [&](const auto& x) {
          using T = std::decay_t<decltype(x)>;
          if constexpr (std::is_same_v<T, std::monostate>) {
          } else if constexpr (requires {
                                 x.size();
                                 x.begin();
                               } &&
                               !std::is_same_v<T, std::string>) {
            f.pod(static_cast<std::uint64_t>(x.size()));
            for (const auto& e : x) f.element(static_cast<typename T::value_type>(e));
          } else {
            f.element(x);
          }
        },
        v.storage());
  }
  return f.h;
}

bool ServerResync::adopt(const GoalMessage& goal, bool may_adopt, ReplyMessage& mirror,
                         std::string& reason) {
  const std::uint64_t digest = valuesDigest(goal.command);
  const auto takes = [&] {
    if (!may_adopt || !current_) return false;
    if (goalSession(goal.goal_id) == goalSession(current_->goal_id)) return false;
    if (digest != current_->digest) return false;
    const ReplyKind k = current_->last.kind;
    return k == ReplyKind::Accepted || k == ReplyKind::Running || k == ReplyKind::Succeeded;
  };
  if (!takes()) {
    delivered_.emplace_back(goal.goal_id, digest);
    if (delivered_.size() > kRemembered) delivered_.pop_front();
    return false;
  }
  aliases_.emplace_back(goal.goal_id, current_->goal_id);
  if (aliases_.size() > kRemembered) aliases_.pop_front();
  mirror = current_->last;
  mirror.goal_id = goal.goal_id;
  reason = fmt::format("goal {:#x} of a restarted client resumes goal {:#x} with the same command",
                       goal.goal_id, current_->goal_id);
  return true;
}

void ServerResync::translateCancel(GoalMessage& cancel) const {
  for (const auto& [alias, target] : aliases_) {
    if (alias == cancel.goal_id) cancel.goal_id = target;
  }
}

void ServerResync::replied(const ReplyMessage& reply, std::vector<ReplyMessage>& mirrors) {
  if (reply.kind == ReplyKind::Accepted) {
    for (const auto& [id, digest] : delivered_) {
      if (id == reply.goal_id) current_ = Current{id, digest, reply};
    }
  } else if (current_ && current_->goal_id == reply.goal_id) {
    current_->last = reply;
  }
  for (const auto& [alias, target] : aliases_) {
    if (target != reply.goal_id) continue;
    mirrors.push_back(reply);
    mirrors.back().goal_id = alias;
  }
}

void logDroppedMessage(std::string_view channel, std::string_view reason) {
  fmt::print(stderr, "canopy: channel '{}': message dropped: {}\n", channel, reason);
}

void logChannelNote(std::string_view channel, std::string_view note) {
  fmt::print(stderr, "canopy: channel '{}': {}\n", channel, note);
}

}  // namespace canopy::transport
