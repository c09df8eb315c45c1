#include "canopy/sim_runner/fleet_run.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <random>

#include "canopy/engine/clock.h"
#include "canopy/engine/host_context.h"
#include "canopy/engine/transition_log.h"
#include "canopy/engine/tree.h"
#include "canopy/format/bundle.h"
#include "canopy/sim/simulator.h"
#include "canopy/sim_launcher/fleet_monitor.h"
#include "canopy/sim_launcher/report_inputs.h"
#include "canopy/sim_launcher/run_report.h"
#include "canopy/transport/in_process.h"

namespace canopy::sim_runner {
namespace {

namespace fs = std::filesystem;
using sim_launcher::FleetMonitor;

constexpr Duration kNever = Duration::max();
/// How often a reliable writer with an unacknowledged sample heartbeats, so how long a lost
/// sample waits for its repair (docs/protocol.md, QoS).
constexpr Duration kRepairPeriod = std::chrono::milliseconds(100);

double seconds(Duration d) {
  return std::chrono::duration<double>(d).count();
}

}  // namespace

struct FleetRun::Impl {
  /// Forwards a host tree's status changes to the listener, stamped with the virtual time.
  class Observer final : public engine::ExecutionObserver {
   public:
    Observer(Impl& run, std::string host) : run_(run), host_(std::move(host)) {}
    void onTicked(std::uint32_t, NodeStatus) override {}
    void onHalted(std::uint32_t) override {}
    void onTransition(std::uint32_t node, NodeStatus from, NodeStatus to) override {
      if (run_.listener) run_.listener->onTransition(run_.nowSeconds(), host_, node, from, to);
    }

   private:
    Impl& run_;
    std::string host_;
  };

  struct Host {
    std::string name;
    bool planner = false;
    std::string robot_type;
    bool open = false;  ///< A robot of an open type: it joins the planner's `for each`.
    format::TreeSpec spec;
    engine::HostContext context;
    std::shared_ptr<sim::Simulator> simulator;  ///< Robots.
    std::unique_ptr<Observer> observer;
    std::unique_ptr<engine::TransitionLog> log;
    std::unique_ptr<engine::Tree> tree;
    Duration period{0};
    Duration next_tick{0};
    Duration wake_at = kNever;
    int life = 0;
    bool up = false;
    std::vector<std::string> logs;
    std::uint32_t last_event_seq = 0;
    double x = 0, y = 0;  ///< Robots: where its latest state put it.
    /// Switched on again: its next state reaches every robot (each has its body).
    bool back_on = false;
  };

  struct LeaseExpiry {
    Duration at;
    std::string robot;
    int life;  ///< The life that was cut.
  };

  /// A scenario's `network` event: `loss` on `robot`'s link from `from` to `to` (every robot's
  /// link when `robot` is empty or the planner).
  struct Burst {
    Duration from, to;
    double loss;
    std::string robot;
  };
  /// What the planner hears of a robot while a burst is on its link, for one of the two ways
  /// the DDS planner can lose it: presence beats, and its writers' liveliness (each asserted
  /// every quarter lease, reliably: docs/agents.md, docs/protocol.md). A beat is dropped with
  /// the link's loss; a dropped or unacknowledged one is repaired at the next heartbeat, 100 ms
  /// later, if the heartbeat, the reader's ACKNACK and the data all get through; a newer beat
  /// replaces it. The robot is lost when nothing got through for a lease (its clients fail),
  /// and back with the next beat that does.
  struct Hearing {
    Duration lease{0};
    Duration last_heard{0};
    Duration next_attempt = kNever;
    int attempts_to_beat = 0;  ///< Repair rounds until the next beat is written.
    bool unacknowledged = false;
    bool lost = false;
  };
  /// A channel on a link, and when the first message it holds back arrives (after the instant).
  struct LinkedChannel {
    transport::InProcessActionChannel* channel;
    std::string robot;
    std::optional<Duration> held;
  };

  FleetRunOptions o;
  RunListener* listener = nullptr;
  engine::MockClock clock;
  sim::WorldConfig world;
  format::BundleManifest manifest;
  std::vector<format::Pose2D> goals;
  transport::InProcessFleet fleet;
  engine::ChannelDirectory directory;
  std::vector<std::unique_ptr<Host>> hosts;  ///< Robots by name, then the planner.
  std::vector<const sim::ScenarioEvent*> power_events;
  std::size_t next_power_event = 0;
  std::vector<LeaseExpiry> leases;    ///< Pending, by time.
  std::vector<sim::RobotState> mail;  ///< States the simulators sent during this instant.
  std::unique_ptr<FleetMonitor> monitor;
  std::vector<Burst> bursts;
  /// By robot, when the scenario has bursts: [0] presence, [1] writer liveliness.
  std::map<std::string, std::array<Hearing, 2>> hearing;
  std::vector<LinkedChannel> linked;
  std::mt19937_64 network_rng;  ///< Seeded by the run's seed: the same drops every run.

  double nowSeconds() const { return seconds(clock.now()); }
  Host* find(std::string_view name) const {
    for (const auto& h : hosts) {
      if (h->name == name) return h.get();
    }
    return nullptr;
  }
  Host& planner() const { return *hosts.back(); }

  void load();
  void startHost(Host& h);
  void powerOff(Host& h);
  void powerOn(Host& h);
  void applyEvents(Duration t);
  void setUpNetwork();
  double lossAt(const std::string& robot, Duration t) const;
  Duration linkDelay(const std::string& robot);
  bool through(double loss, int messages);
  void attempt(const Host& h, Hearing& heard, Duration t);
  void hear(Host& h, std::array<Hearing, 2>& ways, Duration t);
  void networkDue(Duration t);
  void deliverMail();
  bool tickDue(Duration t);
  Duration nextInstant(Duration t) const;
  void writeReport(const std::string& reason);
};

void FleetRun::Impl::load() {
  try {
    world = sim::loadWorld(o.world);
    manifest = format::loadManifest(o.bundle);
  } catch (const std::exception& e) {
    throw RunError(e.what());
  }
  if (o.scenario) world.scenario = *o.scenario;
  world.scenario_path = o.scenario_path;
  world.seed = o.seed;
  if (world.planning_iterations == 0) world.planning_iterations = o.planning_iterations;

  std::vector<std::unique_ptr<Host>> robots;
  std::unique_ptr<Host> planner_host;
  for (const format::BundleHost& bh : manifest.hosts) {
    auto h = std::make_unique<Host>();
    h->name = bh.name;
    h->planner = bh.kind == "planner";
    try {
      h->spec = format::loadBundle(o.bundle, bh.name).tree;
    } catch (const std::exception& e) {
      throw RunError(e.what());
    }
    if (h->planner) {
      planner_host = std::move(h);
      continue;
    }
    if (!world.robots.contains(bh.name)) {
      throw RunError(
          fmt::format("{}: the program's robot `{}` is not in the world", o.world, bh.name));
    }
    robots.push_back(std::move(h));
  }
  if (!planner_host) throw RunError("the bundle has no planner");
  // The world's other robots join as robots of the program's open type.
  std::vector<const format::BundleRobotType*> open_types;
  for (const format::BundleRobotType& t : manifest.robot_types) {
    if (t.open) open_types.push_back(&t);
  }
  for (const auto& entry : world.robots) {
    const std::string& name = entry.first;
    const bool named =
        std::any_of(robots.begin(), robots.end(), [&](const auto& r) { return r->name == name; });
    if (named) continue;
    if (open_types.size() != 1) {
      throw RunError(fmt::format(
          "{}: the world's robot `{}` is not one of the program's robots{}", o.world, name,
          open_types.empty() ? " (and the program has no `robot *: Type` for robots that join)"
                             : " (the program has several open types: name each robot in it)"));
    }
    auto h = std::make_unique<Host>();
    h->name = name;
    h->robot_type = open_types[0]->name;
    h->open = true;
    try {
      h->spec = format::loadBundleForRobot(o.bundle, h->robot_type, name).tree;
    } catch (const std::exception& e) {
      throw RunError(e.what());
    }
    robots.push_back(std::move(h));
  }
  std::sort(robots.begin(), robots.end(),
            [](const auto& a, const auto& b) { return a->name < b->name; });
  for (auto& r : robots) hosts.push_back(std::move(r));
  hosts.push_back(std::move(planner_host));

  for (const format::BundleChannel& ch : manifest.channels) {
    if (ch.name.starts_with("~")) continue;  // an open type's: one per robot, below
    transport::InProcessActionChannel& c = fleet.channel(ch.name);
    directory.addClient(ch.name, c.client());
    directory.addServer(ch.name, c.server());
  }
  std::vector<std::string> robot_names;
  for (auto& h : hosts) {
    h->period =
        h->spec.tick_period > Duration{0} ? h->spec.tick_period : std::chrono::milliseconds(100);
    if (h->planner) continue;
    robot_names.push_back(h->name);
    for (const format::ChannelSpec& ch : h->spec.channels) {
      if (h->open) directory.addServer(ch.name, fleet.channel(ch.name).server());
    }
    h->simulator = std::make_shared<sim::Simulator>(world, h->name);
    h->x = world.robot(h->name).start.x;
    h->y = world.robot(h->name).start.y;
    h->simulator->setStateSink([this](const sim::RobotState& s) { mail.push_back(s); });
  }
  goals = sim_launcher::patrolGoals(planner().spec);
  monitor = std::make_unique<FleetMonitor>(robot_names, goals);
  for (const sim::ScenarioEvent& e : world.scenario.events) {
    if (e.type == sim::ScenarioEvent::Type::PowerOff ||
        e.type == sim::ScenarioEvent::Type::PowerOn) {
      power_events.push_back(&e);
    }
  }
  std::stable_sort(power_events.begin(), power_events.end(),
                   [](const auto* a, const auto* b) { return a->at < b->at; });
  setUpNetwork();
}

void FleetRun::Impl::setUpNetwork() {
  for (const sim::ScenarioEvent& e : world.scenario.events) {
    if (e.type != sim::ScenarioEvent::Type::Network) continue;
    const std::string robot = e.robot == planner().name ? std::string() : e.robot;
    bursts.push_back(Burst{e.at, e.at + e.length, e.loss, robot});
  }
  if (bursts.empty()) return;
  network_rng.seed(0x6e6574776f726bULL ^ o.seed);
  for (const auto& h : hosts) {
    if (h->planner) continue;
    Duration lease = std::chrono::seconds(2);
    for (const format::BundleChannel& ch : manifest.channels) {
      if (ch.server == h->name || (h->open && ch.server == "each_" + h->robot_type)) {
        lease = ch.qos.liveliness_lease;
      }
    }
    for (Hearing& heard : hearing[h->name]) heard.lease = lease;
    for (const format::ChannelSpec& ch : h->spec.channels) {
      transport::InProcessActionChannel& c = fleet.channel(ch.name);
      c.setLink({&clock, [this, robot = h->name] { return linkDelay(robot); }});
      linked.push_back(LinkedChannel{&c, h->name, std::nullopt});
    }
  }
}

double FleetRun::Impl::lossAt(const std::string& robot, Duration t) const {
  double kept = 1.0;  // overlapping bursts drop independently
  for (const Burst& b : bursts) {
    if (t >= b.from && t < b.to && (b.robot.empty() || b.robot == robot)) kept *= 1.0 - b.loss;
  }
  return 1.0 - kept;
}

bool FleetRun::Impl::through(double loss, int messages) {
  std::uniform_real_distribution<double> draw(0.0, 1.0);
  bool all = true;
  for (int i = 0; i < messages; ++i) all = (loss <= 0.0 || draw(network_rng) >= loss) && all;
  return all;
}

Duration FleetRun::Impl::linkDelay(const std::string& robot) {
  // Sent once, dropped with the loss of its moment; then repaired at the writer's heartbeats,
  // each round needing three messages through (heartbeat, ACKNACK, the data again). Every burst
  // ends, so a sample sent into a cut link arrives at the first repair after it.
  const Duration t = clock.now();
  if (through(lossAt(robot, t), 1)) return Duration{0};
  Duration delay = kRepairPeriod;
  while (!through(lossAt(robot, t + delay), 3)) delay += kRepairPeriod;
  return delay;
}

void FleetRun::Impl::attempt(const Host& h, Hearing& heard, Duration t) {
  const double loss = lossAt(h.name, t);
  const int beat_every = static_cast<int>(heard.lease / 4 / kRepairPeriod);
  bool got_through = false;
  if (heard.attempts_to_beat <= 0) {
    heard.attempts_to_beat = std::max(beat_every, 1);
    got_through = through(loss, 1);  // a new beat, written once
    heard.unacknowledged = !got_through;
  } else if (heard.unacknowledged) {
    got_through = through(loss, 3);
    heard.unacknowledged = !got_through;
  }
  --heard.attempts_to_beat;
  if (got_through) {
    heard.last_heard = t;
    heard.lost = false;
  } else if (t - heard.last_heard > heard.lease) {
    heard.lost = true;
  }
  const bool quiet = loss <= 0.0 && !heard.lost && !heard.unacknowledged;
  heard.next_attempt = quiet ? kNever : t + kRepairPeriod;
}

void FleetRun::Impl::hear(Host& h, std::array<Hearing, 2>& ways, Duration t) {
  const auto lost = [&] { return ways[0].lost || ways[1].lost; };
  const bool was_lost = lost();
  for (Hearing& heard : ways) {
    if (heard.next_attempt <= t) attempt(h, heard, t);
  }
  if (!was_lost && lost()) {
    // What the planner's DDS client does when the robot's writers stop asserting liveliness, or
    // its agent when the robot's presence is not heard for a lease: whichever comes first.
    monitor->note(h.name, nowSeconds(), "lease expired: not heard for a lease (network)");
    for (const format::ChannelSpec& ch : h.spec.channels) fleet.channel(ch.name).loseServer();
    if (h.open) fleet.leave(h.robot_type, h.name);
  } else if (was_lost && !lost()) {
    monitor->note(h.name, nowSeconds(), "heard again after a lease expiry (network)");
    if (h.open) fleet.join(h.robot_type, h.name);
  }
}

void FleetRun::Impl::networkDue(Duration t) {
  if (bursts.empty()) return;
  for (const Burst& b : bursts) {
    if (b.from != t) continue;
    for (auto& [robot, ways] : hearing) {
      for (Hearing& heard : ways) {
        if ((!b.robot.empty() && b.robot != robot) || heard.next_attempt != kNever) continue;
        heard.last_heard = t;
        heard.next_attempt = t;
        heard.attempts_to_beat = 0;
      }
    }
  }
  for (auto& [robot, ways] : hearing) {
    Host& h = *find(robot);
    if (h.up) {
      hear(h, ways, t);
    } else {
      // A powered-off robot's lease is the power cut's.
      for (Hearing& heard : ways) heard = Hearing{heard.lease, t};
    }
  }
  // A message the link held back arrives: its two ends take it in at once.
  for (LinkedChannel& l : linked) {
    if (!l.held || *l.held > t) continue;
    l.held.reset();
    for (Host* end : {find(l.robot), &planner()}) {
      if (end->up) end->wake_at = std::min(end->wake_at, t);
    }
  }
}

void FleetRun::Impl::startHost(Host& h) {
  ++h.life;
  h.up = true;
  h.context = {};
  h.context.host = h.name;
  h.context.kind = h.planner ? "planner" : "robot";
  h.context.robot_type = h.robot_type;
  h.context.clock = &clock;
  h.context.settings["sim.world"] = o.world;
  if (h.simulator) h.context.services["sim.robot"] = h.simulator;
  engine::TreeOptions options;
  options.registry = o.registry;
  options.clock = &clock;
  options.channels = &directory;
  options.robots = &fleet.directory();
  options.channel_factory = &fleet;
  options.host = &h.context;
  options.on_diagnostic = [this, name = h.name](const engine::RuntimeDiagnostic& d) {
    monitor->note(name, nowSeconds(), fmt::format("diagnostic: {}: {}", d.path, d.message));
  };
  try {
    h.tree = std::make_unique<engine::Tree>(h.spec, options);
  } catch (const std::exception& e) {
    throw RunError(fmt::format("host `{}`: {}", h.name, e.what()));
  }
  const std::string stem = h.life == 1 ? h.name : fmt::format("{}.{}", h.name, h.life);
  const std::string log = (fs::path(o.report_dir) / (stem + ".trace")).string();
  h.log = std::make_unique<engine::TransitionLog>(log, *h.tree);
  h.logs.push_back(log);
  h.tree->setTransitionLog(h.log.get());
  h.observer = std::make_unique<Observer>(*this, h.name);
  h.tree->setObserver(h.observer.get());
  h.next_tick = clock.now();
  h.wake_at = kNever;
  if (h.open) fleet.join(h.robot_type, h.name);
}

void FleetRun::Impl::powerOff(Host& h) {
  const double t = nowSeconds();
  if (h.planner) {
    // The planner's process dies: its clients go with it; the robots' running goals go on
    // (docs/protocol.md: nothing halts within the lease).
    h.tree.reset();
    h.log.reset();
    h.observer.reset();
    h.up = false;
    monitor->note(h.name, t, "power_off (planner)");
    if (listener) listener->onPower(t, h.name, false);
    return;
  }
  h.simulator->setPowered(false);
  // No halt, no goodbye: the host is gone. Its channels' server ends stay, for its next life.
  h.tree.reset();
  h.log.reset();
  h.observer.reset();
  h.up = false;
  // The body lies in every robot's world (physics, not telemetry: no hearing range).
  const sim::RobotState body = h.simulator->state();
  for (const auto& other : hosts) {
    if (other.get() != &h && other->simulator) other->simulator->updateOther(body);
  }
  Duration lease = std::chrono::seconds(2);
  for (const format::BundleChannel& ch : manifest.channels) {
    if (ch.server == h.name || (h.open && ch.server == "each_" + h.robot_type)) {
      lease = ch.qos.liveliness_lease;
      break;
    }
  }
  const LeaseExpiry expiry{clock.now() + lease, h.name, h.life};
  leases.insert(std::upper_bound(leases.begin(), leases.end(), expiry,
                                 [](const auto& a, const auto& b) { return a.at < b.at; }),
                expiry);
  monitor->setPowered(h.name, false, t, format::Pose2D{body.x, body.y, body.yaw});
  if (listener) listener->onPower(t, h.name, false);
}

void FleetRun::Impl::powerOn(Host& h) {
  const double t = nowSeconds();
  if (h.planner) {
    // A new planner process: new client sessions, whose first goal a robot still running the
    // same command adopts (ServerResync).
    fleet.restartClients(true);
    monitor->note(h.name, t, "power_on (planner)");
    startHost(h);
    if (listener) listener->onPower(t, h.name, true);
    return;
  }
  // A new agent process: new server endpoints, which know none of the old life's goals (the
  // channel's old resync state would adopt a restarted planner's goal into a goal this life
  // never runs).
  for (const format::ChannelSpec& ch : h.spec.channels) fleet.channel(ch.name).restartServer();
  // Its next state, from this instant on, takes the body out of the others' worlds.
  const sim::RobotState where = h.simulator->state();  // it starts where its body stopped
  monitor->setPowered(h.name, true, t, format::Pose2D{where.x, where.y, where.yaw});
  h.back_on = true;
  h.simulator->setPowered(true);
  startHost(h);
  if (listener) listener->onPower(t, h.name, true);
}

void FleetRun::Impl::applyEvents(Duration t) {
  while (next_power_event < power_events.size() && power_events[next_power_event]->at <= t) {
    const sim::ScenarioEvent& e = *power_events[next_power_event++];
    Host* h = find(e.robot);
    if (h == nullptr) continue;  // the scenario check reports it
    if (e.type == sim::ScenarioEvent::Type::PowerOff && h->up) powerOff(*h);
    if (e.type == sim::ScenarioEvent::Type::PowerOn && !h->up) powerOn(*h);
  }
  while (!leases.empty() && leases.front().at <= t) {
    const LeaseExpiry expiry = leases.front();
    leases.erase(leases.begin());
    Host* h = find(expiry.robot);
    // Back within the lease: its new life's writers are alive, nothing is lost.
    if (h->up) continue;
    // What the planner's DDS client does when the robot's writers stop asserting liveliness.
    for (const format::ChannelSpec& ch : h->spec.channels) fleet.channel(ch.name).loseServer();
    if (h->open && !h->up) fleet.leave(h->robot_type, h->name);
  }
}

void FleetRun::Impl::deliverMail() {
  if (mail.empty()) return;
  std::vector<sim::RobotState> states;
  states.swap(mail);
  const double t = nowSeconds();
  for (const sim::RobotState& s : states) {
    monitor->add(sim_launcher::toSample(s), t);
    Host* h = find(s.robot);
    if (s.event_seq != h->last_event_seq) {
      h->last_event_seq = s.event_seq;
      double x = 0, y = 0;
      if (listener && sim_launcher::parseGoalReached(s.last_event, x, y)) {
        listener->onGoalReached(seconds(Duration(s.sim_time_ns)), s.robot, monitor->goalAt(x, y), x,
                                y);
      }
    }
    h->x = s.x;
    h->y = s.y;
    // As over DDS, where a robot listens to the telemetry regions around it (docs/simulator.md):
    // a robot hears the robots within `telemetry_cell` metres, and the simulator uses only those
    // within its sensor range. Every robot hears every robot when the world has no regions.
    const double hearing = world.telemetry_cell;
    const bool everyone = h->back_on;
    h->back_on = false;
    for (const auto& other : hosts) {
      if (other.get() == h || !other->simulator) continue;
      if (!everyone && hearing > 0 && std::hypot(other->x - s.x, other->y - s.y) > hearing) {
        continue;
      }
      other->simulator->updateOther(s);
    }
  }
}

bool FleetRun::Impl::tickDue(Duration t) {
  bool planner_done = false;
  for (const auto& h : hosts) {
    if (!h->up) continue;
    const bool periodic = t >= h->next_tick;
    if (!periodic && t < h->wake_at && t < h->tree->nextDeadline()) continue;
    const NodeStatus status = h->tree->tickOnce();
    h->wake_at = kNever;
    if (periodic) {
      h->next_tick += h->period;
      if (h->next_tick <= t) h->next_tick = t + h->period;  // as TickLoop: no burst
    }
    // Wake-ups this tick caused, on any host (a reply, a finished plan), land `latency` later.
    for (const auto& other : hosts) {
      if (other->up && other->tree->wakeSignal().consume()) {
        other->wake_at = std::min(other->wake_at, t + o.latency);
      }
    }
    if (status != NodeStatus::Running) {
      if (h->planner) {
        planner_done = true;
      } else {
        monitor->note(h->name, nowSeconds(), fmt::format("root ended: {}", toString(status)));
      }
    }
  }
  return planner_done;
}

Duration FleetRun::Impl::nextInstant(Duration t) const {
  Duration next = kNever;
  for (const auto& h : hosts) {
    if (!h->up) continue;
    next = std::min({next, h->next_tick, h->wake_at, h->tree->nextDeadline()});
  }
  if (next_power_event < power_events.size()) {
    next = std::min(next, power_events[next_power_event]->at);
  }
  if (!leases.empty()) next = std::min(next, leases.front().at);
  for (const Burst& b : bursts) {
    if (b.from > t) next = std::min(next, b.from);
  }
  for (const auto& [robot, ways] : hearing) {
    for (const Hearing& heard : ways) next = std::min(next, heard.next_attempt);
  }
  for (const LinkedChannel& l : linked) {
    if (l.held) next = std::min(next, *l.held);
  }
  if (o.duration > 0) {
    next = std::min(
        next, std::chrono::duration_cast<Duration>(std::chrono::duration<double>(o.duration)));
  }
  // Something due now was handled this instant; time always moves on.
  return next <= t ? t + o.latency : next;
}

void FleetRun::Impl::writeReport(const std::string& reason) {
  sim_launcher::RunReportInput in;
  in.program = o.program;
  in.world = o.world;
  in.scenario = o.scenario_path;
  in.bundle = "bundle";
  in.virtual_time = true;
  in.seed = o.seed;
  in.laps_target = o.laps;
  in.stop_reason = reason;
  in.sim_seconds = nowSeconds();
  in.goals = goals;
  in.map = sim_launcher::toReportMap(world.map);
  in.obstacles = sim_launcher::toReportObstacles(world.scenario);
  in.records = monitor->snapshot();
  in.events = monitor->events();
  std::vector<sim_launcher::HostLogs> logs;
  for (const auto& h : hosts) logs.push_back({h->name, h->planner, &h->spec, h->logs});
  std::vector<std::string> warnings;
  sim_launcher::addRunAnalysis(in, world, logs, warnings);
  for (const std::string& w : warnings) in.events.push_back({in.sim_seconds, "-", "warning: " + w});
  sim_launcher::writeRunReport(o.report_dir, in);
}

FleetRun::FleetRun(FleetRunOptions options) : impl_(std::make_unique<Impl>()) {
  impl_->o = std::move(options);
  if (impl_->o.registry == nullptr) impl_->o.registry = &engine::NodeRegistry::global();
  impl_->load();
  for (const auto& h : impl_->hosts) impl_->startHost(*h);
}

FleetRun::~FleetRun() {
  // Trees before the simulators and channels they use.
  for (const auto& h : impl_->hosts) {
    h->tree.reset();
    h->log.reset();
  }
}

std::string FleetRun::run(RunListener* listener) {
  Impl& r = *impl_;
  r.listener = listener;
  std::string reason;
  Duration t{0};
  while (reason.empty()) {
    r.clock.set(t);
    for (const auto& h : r.hosts) {
      if (h->simulator) h->simulator->advanceTo(t);
    }
    r.applyEvents(t);
    r.networkDue(t);
    r.deliverMail();
    const bool planner_done = r.tickDue(t);
    r.deliverMail();
    for (Impl::LinkedChannel& l : r.linked) l.held = l.channel->nextArrival();
    if (listener && !listener->onInstant(r.nowSeconds())) reason = "test decided";
    if (reason.empty() && planner_done) reason = "planner finished";
    if (reason.empty() && r.o.laps > 0 && r.monitor->minLaps() >= r.o.laps) reason = "laps";
    if (reason.empty() && r.o.duration > 0 && r.nowSeconds() >= r.o.duration) reason = "duration";
    if (reason.empty()) t = r.nextInstant(t);
  }
  if (listener) listener->onEnd(r.nowSeconds());
  r.monitor->note("-", r.nowSeconds(), "stop: " + reason);
  for (const auto& h : r.hosts) {
    h->tree.reset();
    h->log.reset();
  }
  r.writeReport(reason);
  return reason;
}

double FleetRun::now() const {
  return impl_->nowSeconds();
}

std::vector<std::string> FleetRun::hosts() const {
  std::vector<std::string> out;
  for (const auto& h : impl_->hosts) out.push_back(h->name);
  return out;
}

std::vector<std::string> FleetRun::robots() const {
  std::vector<std::string> out;
  for (const auto& h : impl_->hosts) {
    if (!h->planner) out.push_back(h->name);
  }
  return out;
}

const format::TreeSpec* FleetRun::tree(const std::string& host) const {
  const Impl::Host* h = impl_->find(host);
  return h ? &h->spec : nullptr;
}

NodeStatus FleetRun::status(const std::string& host, std::uint32_t node) const {
  const Impl::Host* h = impl_->find(host);
  if (h == nullptr || !h->tree || node >= h->tree->size()) return NodeStatus::Idle;
  return h->tree->status(node);
}

std::vector<sim::RobotState> FleetRun::bodies() const {
  std::vector<sim::RobotState> out;
  for (const auto& h : impl_->hosts) {
    if (h->simulator) out.push_back(h->simulator->state());
  }
  return out;
}

const std::vector<format::Pose2D>& FleetRun::goals() const {
  return impl_->goals;
}

const sim::WorldConfig& FleetRun::world() const {
  return impl_->world;
}

std::vector<std::string> FleetRun::nodePaths(const std::string& host) const {
  std::vector<std::string> out;
  const Impl::Host* h = impl_->find(host);
  if (h == nullptr || !h->tree) return out;
  for (std::uint32_t i = 0; i < h->tree->size(); ++i) out.push_back(h->tree->path(i));
  return out;
}

std::vector<std::string> FleetRun::clientChannels() const {
  std::vector<std::string> out;
  const Impl::Host& planner = impl_->planner();
  for (const format::ChannelSpec& ch : planner.spec.channels) {
    if (!ch.name.starts_with("~")) out.push_back(ch.name);
  }
  for (const auto& h : impl_->hosts) {
    if (!h->open) continue;
    for (const format::ChannelSpec& ch : h->spec.channels) out.push_back(ch.name);
  }
  return out;
}

int FleetRun::lapsOf(const std::string& robot) const {
  return impl_->monitor->laps(robot);
}

}  // namespace canopy::sim_runner
