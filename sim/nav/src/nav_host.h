#pragma once

// The simulated robot of one host, shared by every navigation node of its tree. In an agent
// process: the Simulator built from the world file named by the `sim.world` setting, a thread
// stepping it on the agent's clock, and its telemetry (publishing this robot, listening to the
// robots near it). In process (`canopy test`): the host context's "sim.robot" service, a
// Simulator the fleet runner owns and steps on virtual time; no thread, no telemetry, and plans
// are computed on the spot (`synchronous()`).
// The first node of a host constructed creates it; it lives as long as some node holds it.

#include <atomic>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "canopy/engine/clock.h"
#include "canopy/engine/user_node.h"
#include "canopy/sim/simulator.h"
#include "canopy/sim/telemetry.h"

namespace canopy::nav {

class NavHost {
 public:
  /// Throws std::invalid_argument (a missing setting) or the world file's error.
  NavHost(const engine::Clock& tree_clock, const engine::HostContext& host);
  ~NavHost();
  NavHost(const NavHost&) = delete;
  NavHost& operator=(const NavHost&) = delete;

  sim::Simulator& simulator() { return *simulator_; }
  /// Brings the simulation up to the tree clock's now (ticks call this first, so a tree on a
  /// mock clock runs without the stepping thread).
  void catchUp() { simulator_->advanceTo(clock_.now()); }

  /// Whether plans are computed at once on the ticking thread (in process, on virtual time).
  bool synchronous() const { return synchronous_; }

  /// The node's host's NavHost, created from its context on first use.
  static std::shared_ptr<NavHost> acquire(const engine::NodeContext& ctx);

 private:
  void stepLoop(engine::Clock& clock);
  /// Publishes what the simulator queued: only the stepping thread talks to DDS, so a tick never
  /// waits for a write.
  void publishQueued();
  /// Publishes one of this robot's samples and moves the listened neighbourhood with it.
  void publish(const sim::RobotState& state);

  const engine::Clock& clock_;
  std::shared_ptr<sim::Simulator> simulator_;
  bool synchronous_ = false;
  std::unique_ptr<sim::TelemetryPublisher> publisher_;
  std::unique_ptr<sim::TelemetryListener> listener_;
  std::mutex queue_mutex_;
  std::vector<sim::RobotState> queue_;
  engine::WakeSignal stop_signal_;
  std::atomic<bool> stop_{false};
  /// The host's power (HostContext::powered): a switched-off robot neither moves nor publishes.
  std::shared_ptr<const std::atomic<bool>> powered_;
  format::Duration period_{0};  ///< The stepping thread's: the world's telemetry period.
  std::thread stepper_;
};

}  // namespace canopy::nav
