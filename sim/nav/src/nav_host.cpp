#include "nav_host.h"

#include <fmt/format.h>
#include <pthread.h>

#include <cstdio>
#include <map>
#include <mutex>
#include <stdexcept>

#include "canopy/engine/host_context.h"

namespace canopy::nav {

namespace {

/// The least simulated time between two wake-ups of the stepping thread. It wakes once a
/// telemetry period (the physics still steps at the world's fixed `step`, and ticks catch the
/// simulation up themselves), and at once when a tick queued a sample to publish.
constexpr format::Duration kMinStepperPeriod = std::chrono::milliseconds(20);

/// True on a stepping thread, whose own samples it publishes before it sleeps.
thread_local bool t_stepping = false;

std::string requiredSetting(const engine::HostContext& host, std::string_view key) {
  const auto value = host.setting(key);
  if (!value || value->empty()) {
    throw std::invalid_argument(fmt::format(
        "canopy_nav_sim: the setting '{}' is missing (pass --set {}=FILE to the agent)", key, key));
  }
  return std::string(*value);
}

}  // namespace

NavHost::NavHost(const engine::Clock& tree_clock, const engine::HostContext& host)
    : clock_(tree_clock), powered_(host.powered) {
  if (host.host.empty()) {
    throw std::invalid_argument("canopy_nav_sim: the host context names no robot");
  }
  if (auto robot = host.service<sim::Simulator>("sim.robot")) {
    simulator_ = std::move(robot);
    synchronous_ = true;
    return;
  }
  const std::string world_path = requiredSetting(host, "sim.world");
  const std::string scenario(host.setting("sim.scenario").value_or(""));
  // The scenario may switch the planner off and on too (`canopy sim` names it).
  sim::WorldConfig world =
      sim::loadWorld(world_path, scenario, std::string(host.setting("sim.planner").value_or("")));
  if (const auto seed = host.setting("sim.seed")) {
    world.seed = static_cast<std::uint32_t>(std::stoul(std::string(*seed)));
  }
  const bool alone = world.robots.size() == 1;
  const double cell = world.telemetry_cell;
  simulator_ = std::make_shared<sim::Simulator>(std::move(world), host.host, clock_.now());
  // Switched on again where its last life stopped (`canopy sim` passes both).
  if (const auto pose = host.setting("sim.pose")) {
    sim::Pose p;
    if (std::sscanf(std::string(*pose).c_str(), "%lf,%lf,%lf", &p.x, &p.y, &p.yaw) != 3) {
      throw std::invalid_argument(
          fmt::format("canopy_nav_sim: sim.pose `{}` is not x,y,yaw", *pose));
    }
    const double battery = std::stod(std::string(host.setting("sim.battery").value_or("1")));
    simulator_->restore(p, battery);
  }

  if (host.setting("sim.telemetry").value_or("on") != "off") {
    sim::TelemetryOptions options;
    options.domain_id = host.domain_id;
    options.partition = host.partition;
    options.cell_size = cell;
    // Only for a participant of telemetry's own, i.e. when the agent shares none.
    options.discovery_server = std::string(host.setting("sim.discovery_server").value_or(""));
    publisher_ = std::make_unique<sim::TelemetryPublisher>(options, host.host);
    if (host.clock != nullptr) {
      simulator_->setStateSink([this](const sim::RobotState& s) {
        bool first = false;
        {
          std::lock_guard lock(queue_mutex_);
          first = queue_.empty();
          queue_.push_back(s);
        }
        // Samples queued by a tick (an event, a telemetry period it stepped over) go out now,
        // not at the stepper's next period.
        if (first && !t_stepping) stop_signal_.notify();
      });
    } else {
      simulator_->setStateSink([this](const sim::RobotState& s) { publish(s); });
    }
    if (!alone) {
      const sim::Pose start = simulator_->pose();
      listener_ = std::make_unique<sim::TelemetryListener>(
          options, [this](const sim::RobotState& s) { simulator_->updateOther(s); }, start.x,
          start.y);
    }
  }
  // The agent's clock steps the world even while no navigation node runs (Wait, a lost
  // planner), so battery, telemetry and events keep going.
  if (host.clock != nullptr) {
    period_ = std::max(kMinStepperPeriod,
                       std::chrono::duration_cast<format::Duration>(
                           std::chrono::duration<double>(simulator_->world().telemetry_period)));
    // sleepUntil is not const, but a clock's sleep changes nothing the ticking thread reads.
    stepper_ =
        std::thread([this, clock = const_cast<engine::Clock*>(host.clock)] { stepLoop(*clock); });
  }
}

NavHost::~NavHost() {
  stop_ = true;
  stop_signal_.notify();
  if (stepper_.joinable()) stepper_.join();
  listener_.reset();
  if (publisher_) simulator_->setStateSink({});
  publisher_.reset();
}

void NavHost::stepLoop(engine::Clock& clock) {
  pthread_setname_np(pthread_self(), "canopy-nav-step");
  t_stepping = true;
  format::Duration next = clock.now();
  while (!stop_) {
    if (!powered_ || powered_->load()) {
      simulator_->advanceTo(clock.now());
      publishQueued();
    }
    next += period_;
    if (next < clock.now()) next = clock.now();
    clock.sleepUntil(next, stop_signal_);
  }
}

void NavHost::publishQueued() {
  if (!publisher_) return;
  std::vector<sim::RobotState> batch;
  {
    std::lock_guard lock(queue_mutex_);
    batch.swap(queue_);
  }
  for (const sim::RobotState& s : batch) publish(s);
}

void NavHost::publish(const sim::RobotState& state) {
  publisher_->publish(state);
  // The neighbourhood this robot hears follows it (cheap while it stays in its cell).
  if (listener_) listener_->listenAround(state.x, state.y);
}

std::shared_ptr<NavHost> NavHost::acquire(const engine::NodeContext& ctx) {
  // One per host context: an agent has one; an in-process fleet has one per host, and runs
  // several fleets at once with `canopy test -j`.
  static std::mutex mutex;
  static std::map<const engine::HostContext*, std::weak_ptr<NavHost>> hosts;
  std::lock_guard lock(mutex);
  std::weak_ptr<NavHost>& slot = hosts[&ctx.host()];
  if (auto host = slot.lock()) return host;
  std::erase_if(hosts, [](const auto& entry) { return entry.second.expired(); });
  auto host = std::make_shared<NavHost>(ctx.clock(), ctx.host());
  hosts[&ctx.host()] = host;
  return host;
}

}  // namespace canopy::nav
