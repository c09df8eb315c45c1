#pragma once

/// What `canopy agent` is told: the bundle, which host of it to run, and how to reach the other
/// agents (docs/agents.md lists every option). The command line and a JSON config file set the
/// same fields (command_line.h); the command line wins.

#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "canopy/dds/network_profile.h"
#include "canopy/format/value.h"

namespace canopy::agent {

struct AgentOptions {
  std::string bundle_dir;
  /// The hosts the bundle names that this process runs (`--host`, `--hosts r1,r2`)...
  std::vector<std::string> hosts;
  std::string robot_type;  ///< ...or robots of an open type (`--robot-type` with `--name`).
  std::vector<std::string> names;
  std::uint32_t domain = 0;
  std::string partition;
  std::string transport = "udp";          ///< "udp" or "shm".
  format::Duration tick{0};               ///< 0: the bundle's period for the host.
  std::chrono::milliseconds lease{2000};  ///< Liveliness lease of every writer.
  std::string discovery_server;           ///< "ip:port"; empty: multicast discovery.
  std::vector<std::string> plugins;
  std::map<std::string, std::string, std::less<>> settings;  ///< `--set key=value`.
  double speed = 1.0;
  std::optional<std::int64_t> epoch;  ///< CLOCK_MONOTONIC ns; none: the agent's start.
  /// `--start-on-stdin`: the clock stands at 0 until a line `epoch NS` on standard input gives
  /// its origin (`canopy sim` starts every agent's clock at once when the fleet is ready).
  bool start_on_stdin = false;
  /// Transition log file; empty: none. With several hosts it names each host's file through
  /// `{host}` (`logs/{host}.trace`).
  std::string log;
  /// `--secure DIR`: run a DDS Security participant with the host's certificate and the
  /// bundle's signed permissions (docs/security.md); empty: unsecured.
  std::string secure;
  bool view = false;
  bool publish_tree = false;  ///< Node statuses for `canopy monitor` (tree_publisher.h).
  bool quiet = false;
  /// Messages the agent's participant drops (`--network-profile`): a lossy network for tests.
  dds::NetworkProfile network;
  /// `--power-control`: read power switches for this process's robots from standard input
  /// (`off r3`, `on r3 [--set KEY=VALUE]... [--log FILE]`; docs/agents.md), as `canopy sim`
  /// does for robots that share a process.
  bool power_control = false;
  /// `--network-bursts`: the participant can be given loss bursts while it runs, by
  /// `network loss=N%` lines on the power control (the test UDPv4 transport carries everything).
  bool network_bursts = false;

  /// The names of the hosts this process runs: `hosts`, or `names` for robots of an open type.
  const std::vector<std::string>& hostNames() const { return hosts.empty() ? names : hosts; }
  /// The transition log of `host`: `log` with `{host}` replaced; empty when there is none.
  std::string logFor(std::string_view host) const;
};

/// A usage or configuration error; the agent exits 2 with its message.
struct OptionError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// An option's duration: "50ms", "2s", "1.5min" (format/duration.h), a bare number is seconds;
/// not negative. Throws OptionError naming `option`.
format::Duration parseOptionDuration(std::string_view option, std::string_view text);
/// "key=value" into `settings`. Throws OptionError when there is no `=` or the key is empty.
void addSetting(std::string_view assignment,
                std::map<std::string, std::string, std::less<>>& settings);

/// A network profile (dds/network_profile.h): `key=N%` items separated by commas or new
/// lines (`#` comments; keys loss, data, data_frag, heartbeat, acknack, gap; N a whole percent),
/// or the name of a file that holds them. Throws OptionError naming `option` and the item.
dds::NetworkProfile loadNetworkProfile(std::string_view option, const std::string& spec_or_file);

/// `a,b,c` (a `--hosts` or `--names` value) appended to `out`; empty items are refused. Throws
/// OptionError naming `option`.
void addNameList(std::string_view option, std::string_view list, std::vector<std::string>& out);

/// Checks the combination: a bundle, exactly one of --host/--hosts or --robot-type with --name,
/// no host twice, a `{host}` in --log when there are several hosts, --view with one host only, a
/// known transport, a positive speed and lease. Throws OptionError.
void validate(const AgentOptions& options);

}  // namespace canopy::agent
