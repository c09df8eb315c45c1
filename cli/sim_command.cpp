// `canopy sim`: compile the program in-process, then run the planner and one agent per robot on
// the simulator (canopy::sim_launcher), show their progress and write the run report.

#include <unistd.h>

#include <chrono>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "bundle_build.h"
#include "canopy/format/bundle.h"
#include "canopy/format/duration.h"
#include "canopy/security/keys.h"
#include "canopy/security/secure_bundle.h"
#include "canopy/sim_launcher/simulation.h"
#include "commands.h"

namespace canopy::cli {
namespace {

namespace fs = std::filesystem;

constexpr const char* kAgentProgram = "canopy-agent";

std::string readFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path.string());
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

/// `--secure`: signs the bundle's security folder with the keys in `keys`; a throwaway CA made
/// there first (`make`) has a certificate for every host and for the launcher's telemetry
/// reader. Returns an exit status.
int secureBundle(const std::string& keys, bool make, const std::string& bundle) {
  try {
    const std::string manifest_text = readFile(fs::path(bundle) / "manifest.json");
    if (make) {
      security::initFleet(keys);
      for (const format::BundleHost& h : format::readManifest(manifest_text).hosts) {
        security::IssueOptions issue;
        issue.name = h.name;
        issue.valid_for = std::chrono::hours(24);
        security::issueHost(keys, issue);
      }
      security::IssueOptions observer;
      observer.name = sim_launcher::kSimObserver;
      observer.observer = true;
      observer.valid_for = std::chrono::hours(24);
      security::issueHost(keys, observer);
    }
    const security::SecurityPolicy policy = security::policyFor(keys, manifest_text);
    for (const auto& p : policy.problems) {
      std::cerr << "canopy: error: security: " << p.message << '\n';
    }
    if (!policy.problems.empty()) return 1;
    security::writeSecurityFolder(keys, policy, bundle);
  } catch (const std::exception& e) {
    std::cerr << "canopy: error: " << e.what() << '\n';
    return 2;
  }
  return 0;
}

}  // namespace

Command addSim(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "sim", "Run a program on simulated robots: one agent per robot, live progress, a report");
  cmd->footer(
      "Compiles the program, starts one `canopy-agent` per robot on the simulator (plugin\n"
      "canopy_nav_sim) and then the planner, all over DDS on one simulated clock, and shows\n"
      "each robot's goal, state, battery and laps. A lap is reaching every pose of the\n"
      "program's `const goals: Pose2D[]` once. Stops after --laps, --duration or Ctrl-C, and\n"
      "writes the report folder: trajectories.svg, events.log, summary.json, summary.txt,\n"
      "the transition logs (<host>.trace, for `canopy trace`) and each agent's output.\n"
      "The world and scenario files are described in docs/simulator.md.\n"
      "From 10 robots on (--discovery auto) the agents meet through a fast-discovery-server\n"
      "the launcher starts on loopback; agents start --start-window at a time, and any agent\n"
      "still running 5 s after the stop's SIGINT is killed and named in the report.\n"
      "Exit status: 0 stopped as asked, 1 the program has errors or an agent failed, 2 usage.\n"
      "Example:\n"
      "  canopy sim examples/patrol/patrol.task --laps 1 --speed 5");
  struct Options {
    std::string program, world, scenario, report, duration, partition, lease, secure;
    std::string discovery = "auto";
    int start_window = 8;
    int robots_per_process = 0;
    std::vector<std::string> plugins;
    int laps = 0;
    double speed = 1;
    std::uint32_t domain = 0;
    std::string monitor;
    FrontEndOptions front_end;
  };
  auto o = std::make_shared<Options>();
  cmd->add_option("program", o->program, "The .task program")->required()->check(CLI::ExistingFile);
  cmd->add_option("--world", o->world, "The world file (default: world.yaml beside the program)");
  cmd->add_option("--scenario", o->scenario,
                  "A scenario file: timed events (overrides the world's)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--laps", o->laps, "Stop when every robot has done N laps")
      ->check(CLI::NonNegativeNumber);
  cmd->add_option("--duration", o->duration, "Stop after this simulated time: 90, 90s, 2min");
  cmd->add_option("--speed", o->speed, "Simulated seconds per second")
      ->check(CLI::Range(0.01, 1000.0))
      ->capture_default_str();
  cmd->add_option("--report", o->report, "The report folder (default: a new one under /tmp)");
  cmd->add_option("--domain", o->domain, "DDS domain id of the agents")
      ->check(CLI::Range(0, 232))
      ->capture_default_str();
  cmd->add_option("--partition", o->partition, "DDS partition of the agents");
  cmd->add_option("--lease", o->lease,
                  "Liveliness lease of the agents, wall clock (e.g. 1s; default: the agent's)");
  cmd->add_option("--discovery", o->discovery,
                  "DDS discovery: multicast, server (a fast-discovery-server the launcher starts "
                  "on loopback) or auto (server from 10 robots on)")
      ->check(CLI::IsMember({"auto", "multicast", "server"}))
      ->capture_default_str();
  cmd->add_option("--start-window", o->start_window,
                  "Agents starting at once (the rest wait until those are ready; 0: all)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd->add_option("--robots-per-process", o->robots_per_process,
                  "Robots each agent process carries (one participant and one ticking thread; "
                  "0: one each up to 8 robots, then at most 8 robot processes; --secure: one)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  auto* secure = cmd->add_option("--secure", o->secure,
                                 "Run the fleet secured (DDS Security, docs/security.md) with the "
                                 "keys in this folder; alone: a throwaway CA for this run")
                     ->expected(0, 1);
  // One file per `--plugin`, as for `--nodes`: a vector option would take the program's path.
  cmd->add_option("--plugin", o->plugins, "A node plugin (.so) for the robots; repeat for more")
      ->expected(1)
      ->allow_extra_args(false)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll)
      ->check(CLI::ExistingFile);
  cmd->add_option("--monitor", o->monitor, "Serve the live monitor page on [ADDR:]PORT");
  addFrontEndOptions(*cmd, o->front_end);
  return [o, secure] {
    sim_launcher::SimulationOptions s;
    std::error_code error;
    const fs::path exe = fs::read_symlink("/proc/self/exe", error);
    if (error) {
      std::cerr << "canopy: error: cannot find the canopy executable: " << error.message() << '\n';
      return 2;
    }
    s.agent_program = findBeside(exe, "agent", kAgentProgram);
    if (s.agent_program.empty()) {
      std::cerr << "canopy: error: the agent program " << kAgentProgram << " is neither in "
                << (exe.parent_path() / ".." / "agent").lexically_normal().string()
                << " nor beside " << exe.string() << "; build the target canopy-agent\n";
      return 2;
    }
    const std::string plugin = findBeside(exe, "sim/nav", kNavPlugin);
    if (plugin.empty()) {
      std::cerr << "canopy: error: the simulator plugin " << kNavPlugin << " is neither in "
                << (exe.parent_path() / ".." / "sim" / "nav").lexically_normal().string()
                << " nor beside " << exe.string() << "; build the target canopy_nav_sim\n";
      return 2;
    }
    s.plugins.push_back(plugin);
    s.plugins.insert(s.plugins.end(), o->plugins.begin(), o->plugins.end());
    s.program = o->program;
    s.world =
        o->world.empty() ? (fs::path(o->program).parent_path() / "world.yaml").string() : o->world;
    if (!fs::is_regular_file(s.world, error)) {
      std::cerr << "canopy: error: no world file `" << s.world << "` (give one with --world)\n";
      return 2;
    }
    s.world = fs::absolute(s.world).string();
    if (!o->scenario.empty()) s.scenario = fs::absolute(o->scenario).string();
    if (!o->duration.empty()) {
      const format::DurationParse d =
          format::parseDuration(o->duration, format::DurationSyntax::Option);
      if (!d || *d.value <= format::Duration{0}) {
        std::cerr << "canopy: error: --duration: "
                  << (d ? "`" + o->duration + "` is not above 0" : d.error) << '\n';
        return 2;
      }
      s.duration = std::chrono::duration<double>(*d.value).count();
    }
    s.report_dir = o->report.empty() ? newReportDir("sim", o->program) : o->report;
    fs::create_directories(s.report_dir, error);
    if (s.report_dir.empty() || error) {
      std::cerr << "canopy: error: cannot create the report folder `" << s.report_dir << "`\n";
      return 2;
    }
    s.report_dir = fs::absolute(s.report_dir).lexically_normal().string();
    s.bundle = s.report_dir + "/bundle";
    if (int status = compileBundle(o->program, o->front_end, s.bundle); status != 0) {
      return status;
    }
    if (secure->count() > 0) {
      const std::string keys = o->secure.empty() ? s.report_dir + "/keys" : o->secure;
      if (int status = secureBundle(keys, o->secure.empty(), s.bundle); status != 0) return status;
      s.secure = fs::absolute(keys).string();
    }
    s.laps = o->laps;
    s.speed = o->speed;
    s.domain = o->domain;
    s.partition = o->partition;
    s.lease = o->lease;
    using Discovery = sim_launcher::SimulationOptions::Discovery;
    s.discovery = o->discovery == "server"      ? Discovery::Server
                  : o->discovery == "multicast" ? Discovery::Multicast
                                                : Discovery::Auto;
    s.fast_discovery_server = findInPath("fast-discovery-server");
    s.start_window = o->start_window;
    s.robots_per_process = o->robots_per_process;
    s.terminal = ::isatty(1) != 0;
    if (!o->monitor.empty()) {
      s.monitor_command = monitorCommand(exe.string(), o->monitor, s.bundle, s.world, s.secure);
      if (s.monitor_command.empty()) return 2;
    }
    return sim_launcher::runSimulation(s);
  };
}

}  // namespace canopy::cli
