#pragma once

/// What an agent tells the code it loads about the host it runs: the host's name, the bundle's
/// robot type, DDS settings, and the free-form `--set key=value` settings of its command line or
/// config file. User nodes read it in their constructors through NodeContext::host() (e.g. the
/// simulator's nodes find their world file under "sim.world").
///
/// An agent process runs one host and sets the process's context (setHostContext) before it
/// loads plugins and builds the tree. A program that runs several hosts in one process (the
/// in-process fleet of `canopy test`) gives each tree its own context through
/// TreeOptions::host; a tree without one sees the process's. The default is an empty context.

#include <any>
#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

namespace canopy::engine {

class Clock;

struct HostContext {
  std::string host;        ///< `tpu`, `r1`: the name the bundle (or --name) gives this host.
  std::string kind;        ///< "planner" or "robot".
  std::string robot_type;  ///< Robots only.
  std::uint32_t domain_id = 0;
  std::string partition;
  /// The agent's clock (steady, or scaled for a faster-than-real-time simulation); null when
  /// no agent set one.
  const Clock* clock = nullptr;
  std::map<std::string, std::string, std::less<>> settings;
  /// Objects the program running the host hands to its nodes, by name: `canopy test` gives the
  /// simulator's nodes their robot's simulator as "sim.robot". Empty in an agent.
  std::map<std::string, std::any, std::less<>> services;
  /// False once the host's power is cut while its process runs on (a robot of a process that
  /// carries several, docs/agents.md): its tree is no longer ticked, and code with threads of
  /// its own (the simulator's stepping) stops too. Null: always on.
  std::shared_ptr<const std::atomic<bool>> powered;

  bool isPowered() const { return !powered || powered->load(); }

  /// The setting `key`, if given.
  std::optional<std::string_view> setting(std::string_view key) const {
    const auto it = settings.find(key);
    if (it == settings.end()) return std::nullopt;
    return std::string_view(it->second);
  }
  /// The service `key` if there is one holding a std::shared_ptr<T>, else null.
  template <class T>
  std::shared_ptr<T> service(std::string_view key) const {
    const auto it = services.find(key);
    if (it == services.end()) return nullptr;
    const auto* held = std::any_cast<std::shared_ptr<T>>(&it->second);
    return held ? *held : nullptr;
  }
};

/// The process's host context (empty until setHostContext is called).
const HostContext& hostContext();
/// Replaces it; not thread-safe: call before trees are built.
void setHostContext(HostContext context);

}  // namespace canopy::engine
