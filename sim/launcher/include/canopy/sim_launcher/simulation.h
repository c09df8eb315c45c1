#pragma once

/// One run of `canopy sim` after the program is compiled: the robots' agents and then the
/// planner's start over DDS on one shared simulated clock; their telemetry feeds the progress
/// view; the scenario's power_off / power_on events kill and restart robot agents; the run stops
/// after N laps, a duration, the planner's end or SIGINT/SIGTERM; then every agent is stopped
/// with SIGINT (SIGKILL after a bounded wait) and the report is written (run_report.h).
///
/// Report folder layout: bundle/ (the compiled program), logs/<host>[.<life>].{stdout,stderr}
/// (logs/robots-<r1,r2,...>.{stdout,stderr} for a process of several robots),
/// <host>[.<life>].trace (transition logs), trajectories.svg, events.log, summary.json,
/// summary.txt.

#include <chrono>
#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

namespace canopy::sim_launcher {

/// The observer certificate's name the launcher's telemetry reader uses in a secured run.
inline constexpr const char* kSimObserver = "sim_monitor";

struct SimulationOptions {
  std::string agent_program;         ///< The `canopy-agent` executable the agents run.
  std::string bundle;                ///< The compiled bundle folder.
  std::string program;               ///< The .task file, for the report.
  std::string world;                 ///< The world file.
  std::string scenario;              ///< Overrides the world's scenario when not empty.
  std::vector<std::string> plugins;  ///< Node plugins for the robots (canopy_nav_sim first).
  std::string report_dir;            ///< Exists; the report is written here.
  int laps = 0;         ///< Stop when every robot completed this many laps (0: no limit).
  double duration = 0;  ///< Stop after this many simulated seconds (0: no limit).
  double speed = 1;     ///< Simulated seconds per wall second.
  std::uint32_t domain = 0;
  std::string partition;
  std::string lease;  ///< The agents' liveliness lease (wall clock, e.g. "1s"); empty: theirs.
  /// DDS Security (docs/security.md): the keys directory whose certificates the agents and the
  /// launcher's telemetry reader (observer `kSimObserver`) use; the bundle holds the signed
  /// governance and permissions. Empty: unsecured. Secured runs use multicast discovery.
  std::string secure;
  std::chrono::milliseconds ready_timeout{60'000};  ///< Per agent, from its start, wall clock.
  /// Discovery: Auto uses a discovery server from `discovery_threshold` robots on, Server always,
  /// Multicast never. The server is `fast_discovery_server` (Debian's fastdds-tools), started on
  /// a free loopback port before the agents and stopped after them; the agents get
  /// `--discovery-server`, and telemetry goes through the same server.
  enum class Discovery { Auto, Multicast, Server };
  Discovery discovery = Discovery::Auto;
  int discovery_threshold = 10;
  std::string fast_discovery_server;  ///< Empty: Auto falls back to multicast, Server fails.
  /// Agents started but not yet ready at any time: the rest wait, so a large fleet does not
  /// start all at once on a small machine. 0: no limit.
  int start_window = 8;
  /// Robots per agent process (`canopy agent --hosts`): one participant and one ticking thread
  /// for each group, each robot still its own host on the wire. 0: by the fleet's size, one
  /// each up to 8 robots, then at most 8 robot processes.
  int robots_per_process = 0;
  /// How long agents have after SIGINT before they are SIGKILLed (the report says which were).
  std::chrono::milliseconds stop_timeout{5'000};
  /// `--monitor`: the `canopy monitor` command (program first) started once discovery is up,
  /// with --domain, --partition and --discovery-server added, and stopped after the agents;
  /// empty: none. The agents publish their trees for it (`--publish-tree`) either way.
  std::vector<std::string> monitor_command;
  bool terminal = false;        ///< Draw the progress view in place with ANSI escapes.
  std::ostream* out = nullptr;  ///< Progress and messages; std::cout when null.
};

/// Runs the simulation and writes the report. Returns the exit status of `canopy sim`: 0 when
/// it stopped as asked (laps, duration, Ctrl-C, the planner's end), 1 when an agent failed, 2 on
/// bad input (world, scenario, bundle). Installs SIGINT/SIGTERM handlers for its duration.
int runSimulation(const SimulationOptions& options);

}  // namespace canopy::sim_launcher
