#pragma once

/// What an agent tells the code it loads about the host it runs: the host's name, the bundle's
/// robot type, DDS settings, and the free-form `--set key=value` settings of its command line or
/// config file. An agent process runs exactly one host, so there is one context per process: the
/// agent sets it before it loads plugins and builds the tree, and user nodes read it in their
/// constructors (e.g. the simulator's nodes find their world file under "sim.world").
///
/// Tests and tools that build trees without an agent may set it themselves; the default is an
/// empty context.

#include <cstdint>
#include <functional>
#include <map>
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

  /// The setting `key`, if given.
  std::optional<std::string_view> setting(std::string_view key) const {
    const auto it = settings.find(key);
    if (it == settings.end()) return std::nullopt;
    return std::string_view(it->second);
  }
};

/// The process's host context (empty until setHostContext is called).
const HostContext& hostContext();
/// Replaces it; not thread-safe: call before trees are built.
void setHostContext(HostContext context);

}  // namespace canopy::engine
