// The agent's command line, one definition for `canopy-agent` and `canopy agent`: it parses the
// options (the command line wins over the config file) and runs the host.

#include "canopy/agent/command_line.h"

#include <fmt/format.h>

#include <algorithm>
#include <iostream>

#include "canopy/agent/agent.h"
#include "json_config.h"

namespace canopy::agent {
namespace {

/// The options a config file may set, by the key that names them (the long name without
/// dashes).
class ConfigKeys {
 public:
  explicit ConfigKeys(std::vector<CLI::Option*> options) : options_(std::move(options)) {}

  CLI::Option* find(const std::string& key) const {
    for (CLI::Option* o : options_) {
      const auto& names = o->get_lnames();
      if (std::find(names.begin(), names.end(), key) != names.end()) return o;
    }
    return nullptr;
  }

  std::string list() const {
    std::string out;
    for (const CLI::Option* o : options_) out += (out.empty() ? "" : ", ") + o->get_lnames()[0];
    return out;
  }

 private:
  std::vector<CLI::Option*> options_;
};

/// Sets every option of `keys` that the command line did not give from the file at `path`,
/// through the option's own conversion and checks, as CLI11's `set_config` does for a
/// top-level app (CLI11 2.1 reads no config file for a subcommand, and `canopy agent` is one).
/// Throws OptionError naming the file and the key.
void applyConfigFile(const std::string& path, const ConfigKeys& keys) {
  std::vector<CLI::ConfigItem> items;
  try {
    items = JsonConfig().from_file(path);
  } catch (const CLI::FileError&) {
    throw OptionError(fmt::format("{}: cannot read the config file", path));
  } catch (const CLI::ConfigError& e) {
    throw OptionError(fmt::format("{}: {}", path, e.what()));
  }
  for (const CLI::ConfigItem& item : items) {
    CLI::Option* option = keys.find(item.name);
    if (option == nullptr) {
      throw OptionError(
          fmt::format("{}: unknown key `{}` (the keys are {})", path, item.name, keys.list()));
    }
    if (option->count() > 0) continue;  // The command line wins.
    try {
      if (option->get_expected_min() == 0) {
        if (item.inputs.size() != 1) throw CLI::ConversionError::TooManyInputsFlag(item.name);
        option->add_result(option->get_flag_value(item.name, item.inputs[0]));
      } else {
        option->add_result(item.inputs);
      }
      option->run_callback();
    } catch (const CLI::Error& e) {
      throw OptionError(fmt::format("{}: `{}`: {}", path, item.name, e.what()));
    }
  }
}

}  // namespace

std::function<int()> addCommandLine(CLI::App* cmd) {
  cmd->footer(
      "The agent prints `canopy-agent: ready host=NAME` once its endpoints exist; the\n"
      "planner exits 0 when its root succeeds and 1 when it fails; robots run until\n"
      "SIGINT/SIGTERM (running goals are cancelled, exit 0). Bad options, a bad bundle\n"
      "or a refusal (a second agent for the host, a stale bundle) exit 2. docs/agents.md.\n"
      "Examples:\n"
      "  canopy agent patrol/ --host r1 --plugin build/sim/nav/libcanopy_nav_sim.so\n"
      "  canopy agent patrol/ --host tpu --view\n"
      "  canopy agent patrol/ --hosts r1,r2,r3 --log 'logs/{host}.trace'\n"
      "  canopy agent join/ --robot-type Turtle --name t7 --domain 3");
  struct Options {
    agent::AgentOptions agent;
    std::string tick, lease, config, network_profile, host, hosts, name, names;
    std::vector<std::string> settings;
    std::int64_t epoch = 0;
  };
  auto o = std::make_shared<Options>();
  auto& a = o->agent;
  const std::vector<CLI::Option*> before = cmd->get_options();
  cmd->add_option("bundle", a.bundle_dir, "The bundle directory `canopy compile -o` wrote")
      ->required();
  cmd->add_option("--host", o->host, "A host the bundle names (planner or robot)");
  cmd->add_option("--hosts", o->hosts,
                  "Several robots the bundle names, in one process: r1,r2,r3 (one participant, "
                  "one ticking thread; each robot keeps its own tree, topics and presence)");
  cmd->add_option("--robot-type", a.robot_type, "A robot of this open type (`robot *: T`)...");
  cmd->add_option("--name", o->name, "...joining under this name");
  cmd->add_option("--names", o->names, "...or several, in one process: t7,t8");
  cmd->add_option("--domain", a.domain, "DDS domain id, 0 to 232 (default 0)");
  cmd->add_option("--partition", a.partition, "DDS partition; only equal partitions meet");
  cmd->add_option("--transport", a.transport, "udp or shm (default udp)");
  cmd->add_option("--tick", o->tick, "Tick period, e.g. 50ms (default: the bundle's)");
  cmd->add_option("--lease", o->lease, "Liveliness lease, e.g. 2s (default 2s)");
  cmd->add_option("--discovery-server", a.discovery_server,
                  "IP:PORT of a `fastdds discovery` server instead of multicast");
  cmd->add_option("--plugin", a.plugins, "A node plugin (.so); repeatable")
      ->allow_extra_args(false);
  cmd->add_option("--set", o->settings, "KEY=VALUE for the host context's settings; repeatable")
      ->allow_extra_args(false);
  cmd->add_option("--speed", a.speed, "Clock speed (engine::ScaledClock), default 1");
  cmd->add_option("--epoch", o->epoch,
                  "Clock origin as CLOCK_MONOTONIC nanoseconds (default: the agent's start)");
  cmd->add_flag("--start-on-stdin", a.start_on_stdin,
                "The clock stands at 0 until a line `epoch NS` (CLOCK_MONOTONIC ns) on stdin "
                "starts it: canopy sim starts every agent's clock when the whole fleet is ready");
  cmd->add_option("--log", a.log, "Write the transition log to this file");
  cmd->add_option("--secure", a.secure,
                  "DDS Security: a keys directory with this host's certificate and key (the "
                  "permissions come from BUNDLE/security)");
  cmd->add_option("--network-profile", o->network_profile,
                  "Drop messages as a lossy network would: loss=10% (also data, data_frag, "
                  "heartbeat, acknack, gap), or a file of such KEY=N% lines");
  cmd->add_flag("--view", a.view, "A compact live view of the tree on the console");
  cmd->add_flag("--publish-tree", a.publish_tree, "Publish node statuses for canopy monitor");
  cmd->add_flag("--quiet", a.quiet, "Only errors on stderr");
  cmd->add_flag("--power-control", a.power_control,
                "Read power switches from stdin: `off HOST`, `on HOST [--set K=V]... [--log F]` "
                "(canopy sim's power cuts for robots that share a process), and `network "
                "loss=N%` with --network-bursts");
  cmd->add_flag("--network-bursts", a.network_bursts,
                "Let `network loss=N%` lines on stdin drop messages while the agent runs "
                "(scripted loss bursts; UDPv4 through Fast DDS's test transport)");
  std::vector<CLI::Option*> configurable;
  for (CLI::Option* option : cmd->get_options()) {
    if (std::find(before.begin(), before.end(), option) == before.end() &&
        !option->get_lnames().empty()) {
      configurable.push_back(option);
    }
  }
  cmd->add_option("--config", o->config,
                  "A JSON object of these options' values, keyed by their names without dashes");
  return [cmd, o, keys = ConfigKeys(std::move(configurable))] {
    auto& options = o->agent;
    try {
      if (!o->config.empty()) applyConfigFile(o->config, keys);
      if (!o->tick.empty()) options.tick = parseOptionDuration("--tick", o->tick);
      if (!o->lease.empty()) {
        options.lease = std::chrono::duration_cast<std::chrono::milliseconds>(
            parseOptionDuration("--lease", o->lease));
      }
      if (cmd->count("--epoch") > 0) options.epoch = o->epoch;
      if (!o->network_profile.empty()) {
        options.network = loadNetworkProfile("--network-profile", o->network_profile);
      }
      for (const auto& s : o->settings) addSetting(s, options.settings);
      if (!o->host.empty()) options.hosts.push_back(o->host);
      if (!o->hosts.empty()) addNameList("--hosts", o->hosts, options.hosts);
      if (!o->name.empty()) options.names.push_back(o->name);
      if (!o->names.empty()) addNameList("--names", o->names, options.names);
    } catch (const std::exception& e) {
      std::cerr << "canopy-agent: error: " << e.what() << '\n';
      return 2;
    }
    return agent::runAgent(options);
  };
}

}  // namespace canopy::agent
