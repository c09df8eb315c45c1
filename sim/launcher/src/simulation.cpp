#include "canopy/sim_launcher/simulation.h"

#include <arpa/inet.h>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "canopy/dds/fleet_security.h"
#include "canopy/format/bundle.h"
#include "canopy/sim/diagnostics.h"
#include "canopy/sim/scenario.h"
#include "canopy/sim/scenario_check.h"
#include "canopy/sim/telemetry.h"
#include "canopy/sim/world.h"
#include "canopy/sim_launcher/agent_process.h"
#include "canopy/sim_launcher/fleet_monitor.h"
#include "canopy/sim_launcher/progress_view.h"
#include "canopy/sim_launcher/report_inputs.h"
#include "canopy/sim_launcher/run_report.h"
#include "canopy/sim_launcher/trace_analysis.h"

namespace canopy::sim_launcher {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::atomic<int> g_stop_signal{0};

extern "C" void onStopSignal(int signal) {
  g_stop_signal.store(signal);
}

/// An exception escaping a DDS thread (or any crash of the launcher) must not leave agents behind.
[[noreturn]] void killAgentsAndAbort() {
  killAllAgents();
  std::abort();
}

/// A UDP port on loopback that nothing is bound to right now (the kernel's pick), or 0.
int freeLoopbackUdpPort() {
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  if (fd < 0) return 0;
  sockaddr_in address = {};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t length = sizeof address;
  int port = 0;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) == 0 &&
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length) == 0) {
    port = ntohs(address.sin_port);
  }
  ::close(fd);
  return port;
}

/// SIGINT and SIGTERM set a flag for the run loop while the simulation runs.
class StopSignals {
 public:
  StopSignals() {
    g_stop_signal.store(0);
    struct sigaction action = {};
    action.sa_handler = onStopSignal;
    sigemptyset(&action.sa_mask);
    sigaction(SIGINT, &action, &old_int_);
    sigaction(SIGTERM, &action, &old_term_);
  }
  ~StopSignals() {
    sigaction(SIGINT, &old_int_, nullptr);
    sigaction(SIGTERM, &old_term_, nullptr);
  }
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;

 private:
  struct sigaction old_int_ = {};
  struct sigaction old_term_ = {};
};

struct Unit;

struct Host {
  std::string name;
  bool planner = false;
  /// While it is powered off: its body's last state, which the launcher (the world) publishes
  /// for it, and the publisher it does that with.
  std::optional<sim::RobotState> body;
  std::unique_ptr<sim::TelemetryPublisher> body_publisher;
  double body_published = -1e9;
  bool powered = true;
  Unit* unit = nullptr;  ///< The agent process that runs it.
  int life = 1;
  std::vector<std::string> logs;  ///< Transition logs, one per life.
  /// This life's transition log: `<host>.trace`, then `<host>.<life>.trace`.
  std::string nextLog(const std::string& report_dir) {
    const std::string stem = life == 1 ? name : fmt::format("{}.{}", name, life);
    logs.push_back((fs::path(report_dir) / (stem + ".trace")).string());
    return logs.back();
  }
};

/// One agent process and the hosts it runs: the planner alone, a robot alone (a power cut is
/// SIGKILL), or several robots (`--hosts`; a power cut is `off HOST` on its control pipe).
struct Unit {
  std::vector<Host*> hosts;
  std::unique_ptr<AgentProcess> process;
  double cpu_seconds = 0;  ///< Over every run of the process.
  long max_rss_kb = 0;
  bool killed_at_stop = false;
  int burst_loss = 0;  ///< The loss burst it was last told, percent.

  bool shared() const { return hosts.size() > 1; }
  bool planner() const { return hosts.front()->planner; }
  std::string name() const {
    std::string names;
    for (const Host* h : hosts) names += (names.empty() ? "" : ",") + h->name;
    return names;
  }
  /// Adds the resources of the run that just ended.
  void account() {
    if (!process || !process->lastExit()) return;
    cpu_seconds += process->lastExit()->cpu_seconds;
    max_rss_kb = std::max(max_rss_kb, process->lastExit()->max_rss_kb);
  }
};

class Run {
 public:
  explicit Run(const SimulationOptions& o) : o_(o), out_(o.out ? *o.out : std::cout) {}
  int execute();

 private:
  int prepare();
  /// Groups the robots into processes of robots_per_process (docs/simulator.md).
  void groupUnits();
  AgentCommand commandFor(Unit& unit);
  bool startUnit(Unit& unit);
  /// Starts the discovery server when the options ask for one; false when it cannot start.
  bool startDiscoveryServer(std::size_t robots);
  /// Starts `hosts`, at most start_window of them not yet ready at a time, and waits until all
  /// are ready; false on a timeout, an exit or a stop signal.
  bool startAndWait(const std::vector<Unit*>& units);
  /// Whether `unit` is ready; reports and returns false in `ok` when it failed.
  bool readyOrFailed(Unit& unit, Clock::time_point started, bool& ok);
  /// The switches themselves: a killed or restarted process, or a line on a shared one's pipe.
  void powerOff(Host& host);
  void powerOn(Host& host);
  /// The scenario's `network` events: each process is told the loss of the bursts on it now
  /// (the fleet's and its robots', dropping independently).
  void applyNetworkEvents(double now);
  /// Simulated seconds: 0 until the fleet is ready and the clocks start (startClocks).
  double simNow() const {
    if (!clocks_started_) return 0;
    return std::chrono::duration<double>(Clock::now() - epoch_).count() * o_.speed;
  }
  /// Starts every agent's clock, and the launcher's, at one origin: now.
  bool startClocks();
  /// The clocks' origin as an agent reads it (`--epoch NS`, `epoch NS`): CLOCK_MONOTONIC ns.
  std::string epochNanoseconds() const {
    return std::to_string(
        std::chrono::duration_cast<std::chrono::nanoseconds>(epoch_.time_since_epoch()).count());
  }
  void applyPowerEvents(double now);
  /// The bundle's planner host (`tpu`), which a scenario may power-cycle as well; empty if none.
  std::string plannerName() const {
    for (const format::BundleHost& h : manifest_.hosts) {
      if (h.kind == "planner") return h.name;
    }
    return {};
  }
  void publishBodies(double now);
  std::string checkStop(double now);
  void stopAll();
  void writeReport(const std::string& reason, double sim_seconds);
  /// `canopy monitor` (--monitor), when asked for: false when it cannot start.
  bool startWebMonitor();
  std::unique_ptr<AgentProcess> web_monitor_;

  const SimulationOptions& o_;
  std::ostream& out_;
  sim::WorldConfig world_;
  format::BundleManifest manifest_;
  format::TreeSpec planner_tree_;
  std::map<std::string, format::TreeSpec> robot_trees_;
  std::vector<format::Pose2D> goals_;
  std::vector<Host> hosts_;                  ///< Robots first, the planner last.
  std::vector<Unit> units_;                  ///< Likewise; they point into hosts_.
  std::unique_ptr<AgentProcess> discovery_;  ///< The discovery server, when one runs.
  std::string discovery_address_;            ///< Its "ip:port"; empty: multicast.
  double startup_seconds_ = 0;
  std::vector<const sim::ScenarioEvent*> power_events_;
  std::size_t next_power_event_ = 0;
  std::vector<const sim::ScenarioEvent*> network_events_;
  std::unique_ptr<FleetMonitor> monitor_;
  sim::TelemetryOptions telemetry_options_;
  /// Each robot's newest state, for its body when it is switched off.
  std::map<std::string, sim::RobotState> last_states_;
  std::mutex last_states_mutex_;
  Clock::time_point epoch_;
  /// The agents' clocks stand at 0 until the whole fleet is ready, then start together
  /// (`--start-on-stdin`, an `epoch` line on each control pipe): a scenario's times and
  /// --duration count from there, not from a start-up that a busy machine makes long.
  std::atomic<bool> clocks_started_{false};
  Clock::time_point wall_start_;
  bool failed_ = false;
};

int Run::prepare() {
  try {
    manifest_ = format::loadManifest(o_.bundle);
    world_ = sim::loadWorld(o_.world, o_.scenario, plannerName());
  } catch (const sim::DiagnosticError& e) {
    out_ << e.what();  // every problem of the scenario, rendered as the compiler's are
    return 2;
  } catch (const std::exception& e) {
    out_ << "canopy: error: " << e.what() << '\n';
    return 2;
  }
  if (o_.duration > 0) {
    const auto end = std::chrono::duration_cast<std::chrono::nanoseconds>(
        std::chrono::duration<double>(o_.duration));
    const std::vector<sim::Diagnostic> late =
        sim::checkScenario(world_, world_.scenario, end, plannerName());
    if (!late.empty()) out_ << sim::renderDiagnostics(late);  // warnings: the run goes on
  }
  std::vector<std::string> robots;
  for (const format::BundleHost& h : manifest_.hosts) {
    Host host;
    host.name = h.name;
    host.planner = h.kind == "planner";
    try {
      format::LoadedBundle loaded = format::loadBundle(o_.bundle, h.name);
      if (host.planner) {
        planner_tree_ = std::move(loaded.tree);
      } else {
        robot_trees_[h.name] = std::move(loaded.tree);
      }
    } catch (const std::exception& e) {
      out_ << "canopy: error: " << e.what() << '\n';
      return 2;
    }
    if (!host.planner) {
      if (!world_.robots.contains(h.name)) {
        out_ << fmt::format("canopy: error: {}: the program's robot `{}` is not in the world\n",
                            o_.world, h.name);
        return 2;
      }
      robots.push_back(h.name);
    }
    hosts_.push_back(std::move(host));
  }
  std::stable_partition(hosts_.begin(), hosts_.end(), [](const Host& h) { return !h.planner; });
  if (hosts_.empty() || !hosts_.back().planner) {
    out_ << "canopy: error: the bundle has no planner\n";
    return 2;
  }
  goals_ = patrolGoals(planner_tree_);
  if (o_.laps > 0 && goals_.empty()) {
    out_ << "canopy: error: --laps counts visits of the program's `const goals: Pose2D[]`, and "
            "this program has none; use --duration\n";
    return 2;
  }
  for (const sim::ScenarioEvent& e : world_.scenario.events) {
    if (e.type == sim::ScenarioEvent::Type::PowerOff ||
        e.type == sim::ScenarioEvent::Type::PowerOn) {
      power_events_.push_back(&e);
    }
    if (e.type == sim::ScenarioEvent::Type::Network) network_events_.push_back(&e);
  }
  monitor_ = std::make_unique<FleetMonitor>(robots, goals_);
  groupUnits();
  std::error_code ignored;
  fs::create_directories(fs::path(o_.report_dir) / "logs", ignored);
  return 0;
}

/// Up to this many robots the launcher hears their telemetry reliably (see execute()).
constexpr std::size_t kReliableTelemetry = 30;

/// Where a body is, for the event log (FleetMonitor::setPowered).
std::optional<format::Pose2D> bodyPose(const std::optional<sim::RobotState>& body) {
  if (!body) return std::nullopt;
  return format::Pose2D{body->x, body->y, body->yaw};
}

/// The settings that switch a robot on where its body stopped, with the battery it had.
std::vector<std::string> restoreSettings(const sim::RobotState& body) {
  return {fmt::format("sim.pose={:.4f},{:.4f},{:.4f}", body.x, body.y, body.yaw),
          fmt::format("sim.battery={:.4f}", body.battery)};
}

int robotsPerProcess(const SimulationOptions& o, std::size_t robots) {
  // A secured participant has one certificate, and a host's permissions grant its own topics.
  if (!o.secure.empty()) return 1;
  if (o.robots_per_process > 0) return o.robots_per_process;
  // Up to 8 robots, one process each, as on real robots; beyond, at most 8 robot processes:
  // every process costs a participant, its threads and discovery traffic (docs/performance.md).
  return static_cast<int>((robots + 7) / 8);
}

void Run::groupUnits() {
  std::size_t robots = 0;
  for (const Host& h : hosts_) robots += h.planner ? 0 : 1;
  const auto per = static_cast<std::size_t>(robotsPerProcess(o_, robots));
  // As even as the count allows: 30 robots at 4 a process are 8 processes of 3 or 4.
  const std::size_t processes = (robots + per - 1) / std::max<std::size_t>(per, 1);
  std::size_t next = 0;
  for (std::size_t p = 0; p < processes; ++p) {
    const std::size_t size = robots / processes + (p < robots % processes ? 1 : 0);
    Unit unit;
    for (std::size_t k = 0; k < size; ++k) unit.hosts.push_back(&hosts_[next++]);
    units_.push_back(std::move(unit));
  }
  Unit planner;
  planner.hosts.push_back(&hosts_.back());
  units_.push_back(std::move(planner));
  for (Unit& u : units_) {
    for (Host* h : u.hosts) h->unit = &u;
  }
}

AgentCommand Run::commandFor(Unit& unit) {
  AgentCommand c;
  c.executable = o_.agent_program;
  c.args = {o_.bundle};
  std::string log;
  if (!network_events_.empty()) {
    // Every process takes loss bursts on its control pipe (docs/simulator.md, "Network").
    c.args.insert(c.args.end(), {"--power-control", "--network-bursts"});
    c.control_pipe = true;
  }
  if (unit.shared()) {
    if (network_events_.empty()) c.args.push_back("--power-control");
    c.args.insert(c.args.end(), {"--hosts", unit.name()});
    for (Host* h : unit.hosts) h->nextLog(o_.report_dir);  // <host>.trace, by {host}
    log = (fs::path(o_.report_dir) / "{host}.trace").string();
    c.ready_text = "canopy-agent: ready hosts=" + unit.name();
    c.control_pipe = true;
  } else {
    c.args.insert(c.args.end(), {"--host", unit.hosts.front()->name});
    log = unit.hosts.front()->nextLog(o_.report_dir);
  }
  // The fleet is ready, and the clocks start, once the planner's clients have met their
  // servers: its first goals then leave together, not as discovery happens to match them.
  if (unit.planner()) c.ready_text = "canopy-agent: matched host=" + unit.name();
  c.args.insert(c.args.end(), {"--domain", std::to_string(o_.domain), "--speed",
                               fmt::format("{}", o_.speed), "--log", log});
  if (clocks_started_) {
    // A robot switched on again joins a running fleet: its clock starts at the fleet's origin.
    c.args.insert(c.args.end(), {"--epoch", epochNanoseconds()});
  } else {
    c.args.push_back("--start-on-stdin");
    c.control_pipe = true;
  }
  // For `canopy monitor`; a secured fleet's permissions do not grant the tree telemetry topic.
  if (o_.secure.empty()) c.args.push_back("--publish-tree");
  if (!o_.partition.empty()) c.args.insert(c.args.end(), {"--partition", o_.partition});
  if (!o_.lease.empty()) c.args.insert(c.args.end(), {"--lease", o_.lease});
  if (!o_.secure.empty()) c.args.insert(c.args.end(), {"--secure", o_.secure});
  if (!discovery_address_.empty()) {
    c.args.insert(c.args.end(), {"--discovery-server", discovery_address_});
  }
  if (!unit.planner()) {
    for (const std::string& p : o_.plugins) c.args.insert(c.args.end(), {"--plugin", p});
    const Host& first = *unit.hosts.front();
    if (!unit.shared() && first.body) {
      // Switched on again where it stopped, with the battery it had.
      for (const std::string& s : restoreSettings(*first.body)) {
        c.args.insert(c.args.end(), {"--set", s});
      }
    }
    c.args.insert(c.args.end(), {"--set", "sim.world=" + o_.world});
    if (!o_.scenario.empty()) {
      c.args.insert(c.args.end(), {"--set", "sim.scenario=" + o_.scenario, "--set",
                                   "sim.planner=" + hosts_.back().name});
    }
    if (!discovery_address_.empty()) {
      c.args.insert(c.args.end(), {"--set", "sim.discovery_server=" + discovery_address_});
    }
  }
  const std::string stem = unit.shared() ? fmt::format("robots-{}", unit.name())
                           : unit.hosts[0]->life == 1
                               ? unit.hosts[0]->name
                               : fmt::format("{}.{}", unit.hosts[0]->name, unit.hosts[0]->life);
  c.stdout_path = (fs::path(o_.report_dir) / "logs" / (stem + ".stdout")).string();
  c.stderr_path = (fs::path(o_.report_dir) / "logs" / (stem + ".stderr")).string();
  return c;
}

bool Run::startUnit(Unit& unit) {
  AgentCommand command = commandFor(unit);
  if (!unit.process) {
    unit.process = std::make_unique<AgentProcess>(unit.name(), std::move(command));
  } else {
    unit.process->setCommand(std::move(command));
  }
  unit.burst_loss = 0;  // a process starts without loss
  try {
    unit.process->start();
  } catch (const std::exception& e) {
    out_ << "canopy: error: " << e.what() << '\n';
    return false;
  }
  return true;
}

bool Run::startDiscoveryServer(std::size_t robots) {
  using Discovery = SimulationOptions::Discovery;
  const bool wanted =
      o_.discovery == Discovery::Server ||
      (o_.discovery == Discovery::Auto && static_cast<int>(robots) >= o_.discovery_threshold);
  if (!wanted) return true;
  if (!o_.secure.empty()) {
    // Secured participants find nobody through Debian's unsecured fast-discovery-server.
    if (o_.discovery == Discovery::Server) {
      out_ << "canopy: error: --secure runs need multicast discovery: the discovery server is "
              "not secured, and secured agents meet nobody through it\n";
      return false;
    }
    out_ << "canopy sim: secured: multicast discovery (the discovery server is not secured)\n";
    return true;
  }
  if (o_.fast_discovery_server.empty()) {
    if (o_.discovery == Discovery::Auto) {
      out_ << "canopy sim: fast-discovery-server (Debian's fastdds-tools) is not installed; "
              "multicast discovery\n";
      return true;
    }
    out_ << "canopy: error: --discovery server needs fast-discovery-server (fastdds-tools)\n";
    return false;
  }
  const int port = freeLoopbackUdpPort();
  if (port == 0) {
    out_ << "canopy: error: no free loopback UDP port for the discovery server\n";
    return false;
  }
  discovery_address_ = fmt::format("127.0.0.1:{}", port);
  AgentCommand c;
  c.executable = o_.fast_discovery_server;
  c.args = {"-i", "0", "-l", "127.0.0.1", "-p", std::to_string(port)};
  c.stdout_path = (fs::path(o_.report_dir) / "logs" / "discovery-server.stdout").string();
  c.stderr_path = (fs::path(o_.report_dir) / "logs" / "discovery-server.stderr").string();
  c.ready_text = "Server is running";
  discovery_ = std::make_unique<AgentProcess>("discovery-server", std::move(c));
  try {
    discovery_->start();
  } catch (const std::exception& e) {
    out_ << "canopy: error: " << e.what() << '\n';
    return false;
  }
  if (!discovery_->waitReady(std::chrono::seconds(20))) {
    out_ << fmt::format("canopy: error: the discovery server did not start; its stderr:\n{}",
                        discovery_->stderrTail());
    return false;
  }
  out_ << fmt::format("canopy sim: discovery server on {}\n", discovery_address_);
  return true;
}

bool Run::startWebMonitor() {
  if (o_.monitor_command.empty()) return true;
  AgentCommand c;
  c.executable = o_.monitor_command.front();
  c.args.assign(o_.monitor_command.begin() + 1, o_.monitor_command.end());
  c.args.insert(c.args.end(), {"--domain", std::to_string(o_.domain)});
  if (!o_.partition.empty()) c.args.insert(c.args.end(), {"--partition", o_.partition});
  if (!discovery_address_.empty()) {
    c.args.insert(c.args.end(), {"--discovery-server", discovery_address_});
  }
  c.stdout_path = (fs::path(o_.report_dir) / "logs" / "monitor.stdout").string();
  c.stderr_path = (fs::path(o_.report_dir) / "logs" / "monitor.stderr").string();
  c.ready_text = "canopy monitor: serving";
  web_monitor_ = std::make_unique<AgentProcess>("monitor", std::move(c));
  try {
    web_monitor_->start();
  } catch (const std::exception& e) {
    out_ << "canopy: error: " << e.what() << '\n';
    return false;
  }
  if (!web_monitor_->waitReady(std::chrono::seconds(20))) {
    out_ << fmt::format("canopy: error: the monitor did not start; its stderr:\n{}",
                        web_monitor_->stderrTail());
    return false;
  }
  return true;
}

bool Run::readyOrFailed(Unit& unit, Clock::time_point started, bool& ok) {
  if (unit.process->ready()) return true;
  const auto exit = unit.process->poll();
  // The planner makes every robot's channels before it is ready: allow it 2 s per robot (with
  // 100 robot agents saturating the 2 cores it took 110 s).
  const auto timeout = unit.planner()
                           ? std::max<std::chrono::milliseconds>(
                                 o_.ready_timeout, std::chrono::seconds(2 * hosts_.size()))
                           : o_.ready_timeout;
  if (!exit && Clock::now() < started + timeout) return false;
  out_ << fmt::format("canopy: error: the agent of `{}` did not get ready ({}); its stderr:\n{}",
                      unit.name(), exit ? exit->describe() : "timed out",
                      unit.process->stderrTail());
  ok = false;
  return false;
}

bool Run::startClocks() {
  epoch_ = Clock::now();
  const std::string line = "epoch " + epochNanoseconds();
  bool ok = true;
  for (Unit& unit : units_) {
    if (unit.process && !unit.process->send(line)) {
      out_ << fmt::format("canopy: error: cannot start the clock of `{}`: its process is gone\n",
                          unit.name());
      ok = false;
    }
  }
  clocks_started_ = true;
  return ok;
}

bool Run::startAndWait(const std::vector<Unit*>& units) {
  std::vector<std::pair<Unit*, Clock::time_point>> starting;
  std::size_t next = 0;
  bool ok = true;
  while (ok && (next < units.size() || !starting.empty())) {
    if (g_stop_signal.load() != 0) return false;
    std::erase_if(starting, [&](const auto& s) { return readyOrFailed(*s.first, s.second, ok); });
    while (ok && next < units.size() &&
           (o_.start_window <= 0 || static_cast<int>(starting.size()) < o_.start_window)) {
      Unit* unit = units[next++];
      if (!startUnit(*unit)) return false;
      starting.emplace_back(unit, Clock::now());
    }
    if (ok && !starting.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return ok;
}

void Run::applyPowerEvents(double now) {
  while (next_power_event_ < power_events_.size()) {
    const sim::ScenarioEvent& e = *power_events_[next_power_event_];
    const double at = std::chrono::duration<double>(e.at).count();
    if (at > now) return;
    ++next_power_event_;
    auto host = std::find_if(hosts_.begin(), hosts_.end(),
                             [&](const Host& h) { return h.name == e.robot; });
    if (host == hosts_.end()) continue;
    if (e.type == sim::ScenarioEvent::Type::PowerOff && host->powered) {
      powerOff(*host);
    } else if (e.type == sim::ScenarioEvent::Type::PowerOn && !host->powered) {
      powerOn(*host);
    }
  }
}

void Run::applyNetworkEvents(double now) {
  for (Unit& unit : units_) {
    double kept = 1;  // bursts that overlap drop independently, as in canopy test
    for (const sim::ScenarioEvent* e : network_events_) {
      const double from = std::chrono::duration<double>(e->at).count();
      const double to = from + std::chrono::duration<double>(e->length).count();
      const bool here =
          e->robot.empty() || std::any_of(unit.hosts.begin(), unit.hosts.end(),
                                          [&](const Host* h) { return h->name == e->robot; });
      if (here && now >= from && now < to) kept *= 1 - e->loss;
    }
    const int loss = static_cast<int>(std::lround((1 - kept) * 100));
    if (loss == unit.burst_loss || !unit.process || !unit.process->running()) continue;
    if (unit.process->send(fmt::format("network loss={}%", loss))) {
      unit.burst_loss = loss;
      monitor_->note(unit.name(), now, fmt::format("network loss {}%", loss));
    }
  }
}

void Run::powerOff(Host& host) {
  Unit& unit = *host.unit;
  if (unit.shared()) {
    if (!unit.process->send("off " + host.name)) {
      out_ << fmt::format("canopy: warning: cannot switch {} off: its process is gone\n",
                          host.name);
    }
  } else {
    unit.process->kill();
    unit.account();
  }
  host.powered = false;
  // Its body stays where its last sample put it, for the others' sensors.
  {
    std::lock_guard lock(last_states_mutex_);
    const auto last = last_states_.find(host.name);
    if (last != last_states_.end()) host.body = last->second;
  }
  monitor_->setPowered(host.name, false, simNow(), bodyPose(host.body));
  if (!host.body) return;
  host.body->nav_state = sim::NavState::Off;
  host.body->v = host.body->w = 0;
  try {
    host.body_publisher = std::make_unique<sim::TelemetryPublisher>(telemetry_options_, host.name);
  } catch (const std::exception& ex) {
    out_ << "canopy: warning: cannot publish the body of " << host.name << ": " << ex.what()
         << '\n';
  }
}

void Run::powerOn(Host& host) {
  Unit& unit = *host.unit;
  ++host.life;
  host.powered = true;
  monitor_->setPowered(host.name, true, simNow(), bodyPose(host.body));
  host.body_publisher.reset();
  if (unit.shared()) {
    std::string line = fmt::format("on {} --log {}", host.name, host.nextLog(o_.report_dir));
    if (host.body) {
      for (const std::string& s : restoreSettings(*host.body)) line += " --set " + s;
    }
    if (!unit.process->send(line)) failed_ = true;
  } else if (!startUnit(unit)) {
    failed_ = true;
  }
  host.body.reset();
}

/// The powered-off robots' bodies, published for them once a simulated second (the world's
/// physics: a body sends nothing itself; docs/simulator.md, "Power").
void Run::publishBodies(double now) {
  for (Host& h : hosts_) {
    if (!h.body || !h.body_publisher || now - h.body_published < 1.0) continue;
    h.body->sim_time_ns = static_cast<std::int64_t>(now * 1e9);
    h.body_publisher->publish(*h.body);
    h.body_published = now;
  }
}

/// Why the run should stop now, or empty.
std::string Run::checkStop(double now) {
  if (g_stop_signal.load() != 0) return "interrupted";
  if (failed_) return "error";
  if (o_.laps > 0 && monitor_->minLaps() >= o_.laps) return "laps";
  if (o_.duration > 0 && now >= o_.duration) return "duration";
  if (discovery_) {
    if (const auto exit = discovery_->poll()) {
      // Without it no new match is made: agents that have not met yet never will.
      monitor_->note("-", now, "discovery server ended: " + exit->describe());
      out_ << fmt::format("canopy: error: the discovery server ended ({}); its stderr:\n{}",
                          exit->describe(), discovery_->stderrTail(3));
      failed_ = true;
      return "error";
    }
  }
  for (Unit& u : units_) {
    const auto exit = u.process->poll();
    if (!exit) continue;
    u.account();
    if (u.planner()) {
      monitor_->note(u.name(), now, "planner finished: " + exit->describe());
      return exit->code == 0 && exit->signal == 0 ? "planner finished" : "planner failed";
    }
    monitor_->note(u.name(), now, "agent ended unexpectedly: " + exit->describe());
    out_ << fmt::format("canopy: error: the agent of `{}` ended ({}); its stderr:\n{}", u.name(),
                        exit->describe(), u.process->stderrTail());
    failed_ = true;
    return "error";
  }
  return {};
}

void Run::stopAll() {
  // The planner first, so it cancels its goals while the robots still listen; then the robots.
  for (bool planner : {true, false}) {
    for (Unit& u : units_) {
      if (u.planner() == planner && u.process && u.process->running()) u.process->signal(SIGINT);
    }
    // One deadline for the group: agents that hang do not add up their timeouts.
    const auto deadline = Clock::now() + o_.stop_timeout;
    std::vector<std::string> killed;
    for (Unit& u : units_) {
      if (u.planner() != planner || !u.process || !u.process->running()) continue;
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
      if (!u.process->wait(std::max(left, std::chrono::milliseconds(0)))) {
        u.process->kill();
        u.killed_at_stop = true;
        killed.push_back(u.name());
      }
      u.account();
    }
    if (!killed.empty()) {
      out_ << fmt::format(
          "canopy: warning: {} agent(s) did not stop within {} ms of SIGINT; "
          "killed: {}\n",
          killed.size(), o_.stop_timeout.count(), fmt::join(killed, ", "));
    }
  }
  if (discovery_ && discovery_->running()) {
    discovery_->signal(SIGINT);
    if (!discovery_->wait(std::chrono::seconds(2))) discovery_->kill();
  }
}

void Run::writeReport(const std::string& reason, double sim_seconds) {
  RunReportInput in;
  in.program = o_.program;
  in.world = o_.world;
  in.scenario = world_.scenario_path;
  in.bundle = o_.bundle;
  in.speed = o_.speed;
  in.laps_target = o_.laps;
  in.stop_reason = reason;
  in.sim_seconds = sim_seconds;
  in.wall_seconds = std::chrono::duration<double>(Clock::now() - wall_start_).count();
  in.goals = goals_;
  in.map = toReportMap(world_.map);
  in.obstacles = toReportObstacles(world_.scenario);
  in.records = monitor_->snapshot();
  in.events = monitor_->events();
  in.discovery = discovery_address_;
  in.startup_seconds = startup_seconds_;
  for (const Unit& u : units_) {
    ProcessOutcome p{u.name(), "not started", {}};
    for (const Host* h : u.hosts) p.logs.insert(p.logs.end(), h->logs.begin(), h->logs.end());
    if (u.process) {
      p.exit = u.process->running()    ? "running"
               : u.process->lastExit() ? u.process->lastExit()->describe()
                                       : "not started";
    }
    p.cpu_seconds = u.cpu_seconds;
    p.max_rss_kb = u.max_rss_kb;
    p.killed_at_stop = u.killed_at_stop;
    in.processes.push_back(std::move(p));
  }
  std::vector<HostLogs> logs;
  for (const Host& h : hosts_) {
    logs.push_back(
        {h.name, h.planner, h.planner ? &planner_tree_ : &robot_trees_.at(h.name), h.logs});
  }
  std::vector<std::string> warnings;
  addRunAnalysis(in, world_, logs, warnings);
  for (const std::string& w : warnings) out_ << "canopy: warning: " << w << '\n';
  writeRunReport(o_.report_dir, in);
}

int Run::execute() {
  if (int status = prepare(); status != 0) return status;
  StopSignals signals;
  const std::terminate_handler previous = std::set_terminate(killAgentsAndAbort);
  struct RestoreTerminate {
    std::terminate_handler handler;
    ~RestoreTerminate() { std::set_terminate(handler); }
  } restore{previous};
  wall_start_ = Clock::now();
  std::vector<std::string> robots;
  for (const Host& h : hosts_) {
    if (!h.planner) robots.push_back(h.name);
  }
  if (!startDiscoveryServer(robots.size())) return 1;
  if (!startWebMonitor()) return 1;
  std::unique_ptr<sim::TelemetryListener> telemetry;
  try {
    sim::TelemetryOptions options;
    options.domain_id = o_.domain;
    options.partition = o_.partition;
    options.cell_size = world_.telemetry_cell;
    options.discovery_server = discovery_address_;
    // A reliable reader of a hundred robots' telemetry took 60 % of a core (Fast DDS 2.9 makes a
    // system call at every step of every sample through it): beyond kReliableTelemetry robots
    // the launcher reads best effort, and a sample lost on loopback costs at most an event.
    options.reliable = robots.size() <= kReliableTelemetry;
    if (!o_.secure.empty()) {
      // Only this certificate's permissions (read /sim_state) let it hear secured robots.
      options.security = dds::observerSecurity(o_.secure, o_.bundle, kSimObserver);
    }
    telemetry_options_ = options;
    telemetry = std::make_unique<sim::TelemetryListener>(options, [this](const sim::RobotState& s) {
      if (s.nav_state == sim::NavState::Off) return;  // the launcher's own body samples
      monitor_->add(toSample(s), simNow());
      std::lock_guard lock(last_states_mutex_);
      auto& last = last_states_[s.robot];
      if (s.sim_time_ns >= last.sim_time_ns) last = s;
    });
  } catch (const std::exception& e) {
    out_ << "canopy: error: " << e.what() << '\n';
    return 1;
  }
  out_ << fmt::format("canopy sim: {} robots in {} agent processes, speed {}, report in {}\n",
                      robots.size(), units_.size() - 1, o_.speed, o_.report_dir);
  // The robots first (a window of them at a time: discovery is most of an agent's start-up),
  // then the planner.
  std::vector<Unit*> robot_units;
  for (Unit& u : units_) {
    if (!u.planner()) robot_units.push_back(&u);
  }
  const auto first_start = Clock::now();
  const bool started = startAndWait(robot_units) && startAndWait({&units_.back()}) && startClocks();
  startup_seconds_ = std::chrono::duration<double>(Clock::now() - first_start).count();
  std::string reason = !started ? (g_stop_signal.load() != 0 ? "interrupted" : "error") : "";
  ProgressView view(out_, o_.terminal, o_.laps);
  auto last_draw = Clock::now() - std::chrono::seconds(1);
  while (reason.empty()) {
    const double now = simNow();
    applyPowerEvents(now);
    if (!network_events_.empty()) applyNetworkEvents(now);
    publishBodies(now);
    reason = checkStop(now);
    if (Clock::now() - last_draw >= std::chrono::milliseconds(o_.terminal ? 200 : 100)) {
      view.update(monitor_->snapshot(), now);
      last_draw = Clock::now();
    }
    if (reason.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  const double sim_seconds = simNow();
  monitor_->note("-", sim_seconds, "stop: " + reason);
  view.finish(monitor_->snapshot(), sim_seconds);
  stopAll();
  telemetry.reset();
  writeReport(reason, sim_seconds);
  out_ << fmt::format("canopy sim: stopped ({}) after {:.1f} s simulated; report: {}\n", reason,
                      sim_seconds, o_.report_dir);
  out_ << fmt::format("  summary: {}/summary.txt\n  picture: {}/trajectories.svg\n", o_.report_dir,
                      o_.report_dir);
  return reason == "error" || reason == "planner failed" ? 1 : 0;
}

}  // namespace

int runSimulation(const SimulationOptions& options) {
  Run run(options);
  return run.execute();
}

}  // namespace canopy::sim_launcher
