#include "canopy/engine/remote_channel.h"

#include <fmt/format.h>

#include <type_traits>
#include <utility>
#include <variant>

namespace canopy::engine {

namespace {

bool isTerminal(ReplyKind kind) {
  return kind == ReplyKind::Rejected || kind == ReplyKind::Succeeded || kind == ReplyKind::Failed ||
         kind == ReplyKind::Canceled || kind == ReplyKind::Skipped || kind == ReplyKind::ServerLost;
}

}  // namespace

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

InProcessActionChannel::InProcessActionChannel(std::string name)
    : name_(std::move(name)), client_(*this), server_(*this) {}

void InProcessActionChannel::loseServer() {
  std::optional<std::uint64_t> outstanding;
  std::uint64_t session = 0;
  {
    std::lock_guard lock(to_server_.mutex);
    outstanding = std::exchange(client_.outstanding_, std::nullopt);
    session = client_.session_;
  }
  if (outstanding) {
    deliverToClient(ReplyMessage{(session << 32) | *outstanding, ReplyKind::ServerLost, {}});
  }
}

void InProcessActionChannel::restartClient(bool resync) {
  std::lock_guard lock(to_server_.mutex);
  client_.outstanding_.reset();
  ++client_.session_;
  client_.resync_next_ = resync;
  std::lock_guard replies_lock(to_client_.mutex);
  replies_.clear();
}

void InProcessActionChannel::deliverToClient(ReplyMessage message) {
  std::function<void()> wake;
  {
    std::lock_guard lock(to_client_.mutex);
    replies_.push_back(std::move(message));
    wake = to_client_.wake;
  }
  if (wake) wake();
}

void InProcessActionChannel::serverSend(ReplyMessage message) {
  std::vector<ReplyMessage> mirrors;
  resync_.replied(message, mirrors);
  deliverToClient(std::move(message));
  for (auto& m : mirrors) deliverToClient(std::move(m));
}

void InProcessActionChannel::Client::send(GoalMessage message) {
  std::function<void()> wake;
  {
    std::lock_guard lock(c_.to_server_.mutex);
    bool may_adopt = false;
    if (message.kind == GoalMessageKind::Goal) {
      outstanding_ = message.goal_id;
      may_adopt = std::exchange(resync_next_, false);
    } else if (outstanding_ == message.goal_id) {
      outstanding_.reset();
    }
    message.goal_id = (std::uint64_t{session_} << 32) | (message.goal_id & 0xffffffffu);
    c_.goals_.push_back(QueuedGoal{std::move(message), may_adopt});
    wake = c_.to_server_.wake;
  }
  if (wake) wake();
}

bool InProcessActionChannel::Client::poll(ReplyMessage& out) {
  for (;;) {
    std::uint32_t session = 0;
    {
      std::lock_guard lock(c_.to_server_.mutex);
      session = session_;
    }
    {
      std::lock_guard lock(c_.to_client_.mutex);
      if (c_.replies_.empty()) return false;
      out = std::move(c_.replies_.front());
      c_.replies_.pop_front();
    }
    if (goalSession(out.goal_id) != session) {
      logDroppedMessage(c_.name_,
                        fmt::format("status for goal {:#x} of another client", out.goal_id));
      continue;
    }
    out.goal_id &= 0xffffffffu;
    if (isTerminal(out.kind)) {
      std::lock_guard lock(c_.to_server_.mutex);
      if (outstanding_ == out.goal_id) outstanding_.reset();
    }
    return true;
  }
}

void InProcessActionChannel::Client::setWakeCallback(std::function<void()> wake) {
  std::lock_guard lock(c_.to_client_.mutex);
  c_.to_client_.wake = std::move(wake);
}

void InProcessActionChannel::Server::send(ReplyMessage message) {
  c_.serverSend(std::move(message));
}

bool InProcessActionChannel::Server::poll(GoalMessage& out) {
  for (;;) {
    std::string reason;
    ServerGoalFilter::Verdict verdict;
    bool may_adopt = false;
    {
      std::lock_guard lock(c_.to_server_.mutex);
      if (c_.goals_.empty()) return false;
      out = std::move(c_.goals_.front().message);
      may_adopt = c_.goals_.front().may_adopt;
      c_.goals_.pop_front();
      verdict = c_.filter_.admit(out, reason);
    }
    if (verdict == ServerGoalFilter::Verdict::Deliver) {
      if (out.kind == GoalMessageKind::Cancel) {
        c_.resync_.translateCancel(out);
        return true;
      }
      ReplyMessage mirror;
      if (!c_.resync_.adopt(out, may_adopt, mirror, reason)) return true;
      logChannelNote(c_.name_, reason);
      c_.deliverToClient(std::move(mirror));
      continue;
    }
    logDroppedMessage(c_.name_, reason);
    if (verdict == ServerGoalFilter::Verdict::AnswerCanceled) {
      c_.deliverToClient(ReplyMessage{out.goal_id, ReplyKind::Canceled, {}});
    }
  }
}

void InProcessActionChannel::Server::setWakeCallback(std::function<void()> wake) {
  std::lock_guard lock(c_.to_server_.mutex);
  c_.to_server_.wake = std::move(wake);
}

void ChannelDirectory::addClient(std::string name, ActionClientEndpoint& endpoint) {
  clients_[std::move(name)] = &endpoint;
}

void ChannelDirectory::addServer(std::string name, ActionServerEndpoint& endpoint) {
  servers_[std::move(name)] = &endpoint;
}

ActionClientEndpoint* ChannelDirectory::client(std::string_view name) const {
  const auto it = clients_.find(name);
  return it == clients_.end() ? nullptr : it->second;
}

ActionServerEndpoint* ChannelDirectory::server(std::string_view name) const {
  const auto it = servers_.find(name);
  return it == servers_.end() ? nullptr : it->second;
}

}  // namespace canopy::engine
