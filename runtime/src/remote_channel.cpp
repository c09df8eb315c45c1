#include "canopy/runtime/remote_channel.h"

namespace canopy::runtime {

InProcessActionChannel::InProcessActionChannel() : client_(*this), server_(*this) {}

void InProcessActionChannel::Client::send(GoalMessage message) {
  std::function<void()> wake;
  {
    std::lock_guard lock(c_.to_server_.mutex);
    c_.goals_.push_back(std::move(message));
    wake = c_.to_server_.wake;
  }
  if (wake) wake();
}

bool InProcessActionChannel::Client::poll(ReplyMessage& out) {
  std::lock_guard lock(c_.to_client_.mutex);
  if (c_.replies_.empty()) return false;
  out = std::move(c_.replies_.front());
  c_.replies_.pop_front();
  return true;
}

void InProcessActionChannel::Client::setWakeCallback(std::function<void()> wake) {
  std::lock_guard lock(c_.to_client_.mutex);
  c_.to_client_.wake = std::move(wake);
}

void InProcessActionChannel::Server::send(ReplyMessage message) {
  std::function<void()> wake;
  {
    std::lock_guard lock(c_.to_client_.mutex);
    c_.replies_.push_back(std::move(message));
    wake = c_.to_client_.wake;
  }
  if (wake) wake();
}

bool InProcessActionChannel::Server::poll(GoalMessage& out) {
  std::lock_guard lock(c_.to_server_.mutex);
  if (c_.goals_.empty()) return false;
  out = std::move(c_.goals_.front());
  c_.goals_.pop_front();
  return true;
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
