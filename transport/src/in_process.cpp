#include "canopy/transport/in_process.h"

#include <fmt/format.h>

#include <algorithm>
#include <utility>

namespace canopy::transport {

namespace {

bool isTerminal(ReplyKind kind) {
  return kind == ReplyKind::Rejected || kind == ReplyKind::Succeeded || kind == ReplyKind::Failed ||
         kind == ReplyKind::Canceled || kind == ReplyKind::Skipped || kind == ReplyKind::ServerLost;
}

}  // namespace

InProcessActionChannel::InProcessActionChannel(std::string name)
    : name_(std::move(name)), client_(*this), server_(*this) {}

void InProcessActionChannel::setLink(ChannelLink link) {
  std::scoped_lock lock(to_server_.mutex, to_client_.mutex);
  link_ = std::move(link);
}

std::optional<engine::Duration> InProcessActionChannel::nextArrival() {
  const engine::Duration t = now();
  std::optional<engine::Duration> next;
  {
    std::lock_guard lock(to_server_.mutex);
    if (!goals_.empty() && goals_.front().arrives > t) next = goals_.front().arrives;
  }
  std::lock_guard lock(to_client_.mutex);
  if (!replies_.empty() && replies_.front().arrives > t) {
    next = next ? std::min(*next, replies_.front().arrives) : replies_.front().arrives;
  }
  return next;
}

engine::Duration InProcessActionChannel::arrival(engine::Duration& last) const {
  const engine::Duration t = now();
  last = std::max(last, link_.delay ? t + link_.delay() : t);
  return last;
}

void InProcessActionChannel::loseServer() {
  std::optional<std::uint64_t> outstanding;
  std::uint64_t session = 0;
  {
    std::lock_guard lock(to_server_.mutex);
    outstanding = std::exchange(client_.outstanding_, std::nullopt);
    session = client_.session_;
  }
  if (!outstanding) return;
  // Local to the client, as the DDS listener's liveliness report: after the replies that have
  // arrived, ahead of whatever the link still holds (which then concerns a goal the client no
  // longer waits for).
  std::function<void()> wake;
  {
    std::lock_guard lock(to_client_.mutex);
    const engine::Duration t = now();
    const auto held = std::find_if(replies_.begin(), replies_.end(),
                                   [&](const QueuedReply& r) { return r.arrives > t; });
    replies_.insert(
        held,
        QueuedReply{ReplyMessage{(session << 32) | *outstanding, ReplyKind::ServerLost, {}}, t});
    wake = to_client_.wake;
  }
  if (wake) wake();
}

void InProcessActionChannel::restartClient(bool resync) {
  std::lock_guard lock(to_server_.mutex);
  client_.outstanding_.reset();
  ++client_.session_;
  client_.resync_next_ = resync;
  std::lock_guard replies_lock(to_client_.mutex);
  replies_.clear();
}

void InProcessActionChannel::restartServer() {
  std::lock_guard lock(to_server_.mutex);
  filter_ = ServerGoalFilter();
  resync_ = ServerResync();
}

void InProcessActionChannel::deliverToClient(ReplyMessage message) {
  std::function<void()> wake;
  {
    std::lock_guard lock(to_client_.mutex);
    replies_.push_back(QueuedReply{std::move(message), arrival(last_reply_arrival_)});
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
    c_.goals_.push_back(
        QueuedGoal{std::move(message), may_adopt, c_.arrival(c_.last_goal_arrival_)});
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
      if (c_.replies_.empty() || c_.replies_.front().arrives > c_.now()) return false;
      out = std::move(c_.replies_.front().message);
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
      if (c_.goals_.empty() || c_.goals_.front().arrives > c_.now()) return false;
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

namespace {

/// A non-owning view of an in-process channel's client end, so the tree can own "its" endpoint
/// while the channel outlives it (a robot that rejoins gets the same channel).
class ClientView final : public ActionClientEndpoint {
 public:
  explicit ClientView(ActionClientEndpoint& inner) : inner_(inner) {}
  ~ClientView() override { inner_.setWakeCallback({}); }
  void send(GoalMessage message) override { inner_.send(std::move(message)); }
  bool poll(ReplyMessage& out) override { return inner_.poll(out); }
  void setWakeCallback(std::function<void()> wake) override {
    inner_.setWakeCallback(std::move(wake));
  }

 private:
  ActionClientEndpoint& inner_;
};

}  // namespace

InProcessActionChannel& InProcessFleet::channel(const std::string& name) {
  std::lock_guard lock(mutex_);
  auto& slot = channels_[name];
  if (!slot) slot = std::make_unique<InProcessActionChannel>(name);
  return *slot;
}

void InProcessFleet::restartClients(bool resync) {
  std::lock_guard lock(mutex_);
  for (auto& [name, channel] : channels_) channel->restartClient(resync);
}

ChannelDirectory InProcessFleet::serverDirectory(const std::vector<std::string>& names) {
  ChannelDirectory d;
  for (const std::string& name : names) d.addServer(name, channel(name).server());
  return d;
}

std::size_t InProcessFleet::clientsMade() const {
  std::lock_guard lock(mutex_);
  return clients_made_;
}

std::unique_ptr<ActionClientEndpoint> InProcessFleet::makeClient(const std::string& name) {
  InProcessActionChannel& c = channel(name);
  std::lock_guard lock(mutex_);
  ++clients_made_;
  return std::make_unique<ClientView>(c.client());
}

}  // namespace canopy::transport
