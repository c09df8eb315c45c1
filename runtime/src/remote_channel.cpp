#include "canopy/runtime/remote_channel.h"

#include <fmt/format.h>

#include <utility>

namespace canopy::runtime {

namespace {

bool isTerminal(ReplyKind kind) {
  return kind == ReplyKind::Rejected || kind == ReplyKind::Succeeded || kind == ReplyKind::Failed ||
         kind == ReplyKind::Canceled || kind == ReplyKind::ServerLost;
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

void logDroppedMessage(std::string_view channel, std::string_view reason) {
  fmt::print(stderr, "canopy: channel '{}': message dropped: {}\n", channel, reason);
}

InProcessActionChannel::InProcessActionChannel(std::string name)
    : name_(std::move(name)), client_(*this), server_(*this) {}

void InProcessActionChannel::loseServer() {
  std::optional<std::uint64_t> outstanding;
  {
    std::lock_guard lock(to_server_.mutex);
    outstanding = std::exchange(client_.outstanding_, std::nullopt);
  }
  if (outstanding) deliverToClient(ReplyMessage{*outstanding, ReplyKind::ServerLost, {}});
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

void InProcessActionChannel::Client::send(GoalMessage message) {
  std::function<void()> wake;
  {
    std::lock_guard lock(c_.to_server_.mutex);
    if (message.kind == GoalMessageKind::Goal) {
      outstanding_ = message.goal_id;
    } else if (outstanding_ == message.goal_id) {
      outstanding_.reset();
    }
    c_.goals_.push_back(std::move(message));
    wake = c_.to_server_.wake;
  }
  if (wake) wake();
}

bool InProcessActionChannel::Client::poll(ReplyMessage& out) {
  {
    std::lock_guard lock(c_.to_client_.mutex);
    if (c_.replies_.empty()) return false;
    out = std::move(c_.replies_.front());
    c_.replies_.pop_front();
  }
  if (isTerminal(out.kind)) {
    std::lock_guard lock(c_.to_server_.mutex);
    if (outstanding_ == out.goal_id) outstanding_.reset();
  }
  return true;
}

void InProcessActionChannel::Client::setWakeCallback(std::function<void()> wake) {
  std::lock_guard lock(c_.to_client_.mutex);
  c_.to_client_.wake = std::move(wake);
}

void InProcessActionChannel::Server::send(ReplyMessage message) {
  c_.deliverToClient(std::move(message));
}

bool InProcessActionChannel::Server::poll(GoalMessage& out) {
  for (;;) {
    std::string reason;
    ServerGoalFilter::Verdict verdict;
    {
      std::lock_guard lock(c_.to_server_.mutex);
      if (c_.goals_.empty()) return false;
      out = std::move(c_.goals_.front());
      c_.goals_.pop_front();
      verdict = c_.filter_.admit(out, reason);
    }
    if (verdict == ServerGoalFilter::Verdict::Deliver) return true;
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

}  // namespace canopy::runtime
