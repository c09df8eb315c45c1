#include "supervised_client.h"

namespace canopy::agent {

namespace {
bool ends(engine::ReplyKind kind) {
  using K = engine::ReplyKind;
  return kind == K::Rejected || kind == K::Succeeded || kind == K::Failed || kind == K::Canceled ||
         kind == K::Skipped || kind == K::ServerLost;
}
}  // namespace

void SupervisedClient::send(engine::GoalMessage message) {
  {
    std::lock_guard lock(mutex_);
    if (message.kind == engine::GoalMessageKind::Goal) {
      outstanding_ = message.goal_id;
    } else if (outstanding_ == message.goal_id) {
      outstanding_.reset();
    }
  }
  inner_.send(std::move(message));
}

bool SupervisedClient::poll(engine::ReplyMessage& out) {
  std::lock_guard lock(mutex_);
  if (!injected_.empty()) {
    out = std::move(injected_.front());
    injected_.pop_front();
    return true;
  }
  if (!inner_.poll(out)) return false;
  if (outstanding_ == out.goal_id && ends(out.kind)) outstanding_.reset();
  return true;
}

void SupervisedClient::setWakeCallback(std::function<void()> wake) {
  {
    std::lock_guard lock(mutex_);
    wake_ = wake;
  }
  inner_.setWakeCallback(std::move(wake));
}

void SupervisedClient::serverLeft() {
  std::function<void()> wake;
  {
    std::lock_guard lock(mutex_);
    if (!outstanding_) return;
    engine::ReplyMessage lost;
    lost.goal_id = *outstanding_;
    lost.kind = engine::ReplyKind::ServerLost;
    injected_.push_back(std::move(lost));
    outstanding_.reset();
    wake = wake_;
  }
  if (wake) wake();
}

}  // namespace canopy::agent
