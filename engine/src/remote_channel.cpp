#include "canopy/engine/remote_channel.h"

namespace canopy::engine {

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
