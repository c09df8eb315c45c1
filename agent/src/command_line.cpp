// The agent's command line, one definition for `canopy-agent` and `canopy agent`: it parses the
// options (the command line wins over the config file) and runs the host.

#include "canopy/agent/command_line.h"

#include <iostream>
#include <set>

#include "canopy/agent/agent.h"

namespace canopy::agent {

std::function<int()> addCommandLine(CLI::App* cmd) {
  cmd->footer(
      "The agent prints `canopy-agent: ready host=NAME` once its endpoints exist; the\n"
      "planner exits 0 when its root succeeds and 1 when it fails; robots run until\n"
      "SIGINT/SIGTERM (running goals are cancelled, exit 0). Bad options, a bad bundle\n"
      "or a refusal (a second agent for the host, a stale bundle) exit 2. docs/agents.md.\n"
      "Examples:\n"
      "  canopy agent patrol/ --host r1 --plugin build/sim/nav/libcanopy_nav_sim.so\n"
      "  canopy agent patrol/ --host tpu --view\n"
      "  canopy agent join/ --robot-type Turtle --name t7 --domain 3");
  struct Options {
    agent::AgentOptions agent;
    std::string tick, lease, config;
    std::vector<std::string> settings;
    std::int64_t epoch = 0;
  };
  auto o = std::make_shared<Options>();
  auto& a = o->agent;
  cmd->add_option("bundle", a.bundle_dir, "The bundle directory `canopy compile -o` wrote")
      ->required();
  cmd->add_option("--host", a.host, "A host the bundle names (planner or robot)");
  cmd->add_option("--robot-type", a.robot_type, "A robot of this open type (`robot *: T`)...");
  cmd->add_option("--name", a.name, "...joining under this name");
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
  cmd->add_option("--log", a.log, "Write the transition log to this file");
  cmd->add_option("--config", o->config, "A JSON object with the same keys, without dashes");
  cmd->add_flag("--view", a.view, "A compact live view of the tree on the console");
  cmd->add_flag("--quiet", a.quiet, "Only errors on stderr");
  return [cmd, o] {
    auto& options = o->agent;
    try {
      if (!o->tick.empty()) options.tick = agent::parseDuration(o->tick);
      if (!o->lease.empty()) {
        options.lease =
            std::chrono::duration_cast<std::chrono::milliseconds>(agent::parseDuration(o->lease));
      }
      if (cmd->count("--epoch") > 0) options.epoch = o->epoch;
      for (const auto& s : o->settings) agent::addSetting(s, options.settings);
      if (!o->config.empty()) {
        agent::applyConfigFile(o->config, options, [cmd](std::string_view key) {
          return cmd->count("--" + std::string(key)) > 0;
        });
      }
    } catch (const std::exception& e) {
      std::cerr << "canopy-agent: error: " << e.what() << '\n';
      return 2;
    }
    return agent::runAgent(options);
  };
}

}  // namespace canopy::agent
