#pragma once

// The simulated robot one agent process runs, shared by every navigation node of its tree:
// the Simulator built from the world file named by the `sim.world` setting, a thread stepping it
// on the agent's clock, and its telemetry (publishing this robot, listening to the robots near
// it).
// The first node constructed creates it; it lives as long as some node holds it.

#include <atomic>
#include <memory>
#include <mutex>
#include <thread>
#include <vector>

#include "canopy/engine/clock.h"
#include "canopy/sim/simulator.h"
#include "canopy/sim/telemetry.h"

namespace canopy::nav {

class NavHost {
 public:
  /// Throws std::invalid_argument (a missing setting) or the world file's error.
  explicit NavHost(const engine::Clock& tree_clock);
  ~NavHost();
  NavHost(const NavHost&) = delete;
  NavHost& operator=(const NavHost&) = delete;

  sim::Simulator& simulator() { return *simulator_; }
  /// Brings the simulation up to the tree clock's now (ticks call this first, so a tree on a
  /// mock clock runs without the stepping thread).
  void catchUp() { simulator_->advanceTo(clock_.now()); }

  /// The process's host, created from hostContext() on first use.
  static std::shared_ptr<NavHost> acquire(const engine::Clock& tree_clock);

 private:
  void stepLoop(engine::Clock& clock);
  /// Publishes what the simulator queued: only the stepping thread talks to DDS, so a tick never
  /// waits for a write.
  void publishQueued();
  /// Publishes one of this robot's samples and moves the listened neighbourhood with it.
  void publish(const sim::RobotState& state);

  const engine::Clock& clock_;
  std::unique_ptr<sim::Simulator> simulator_;
  std::unique_ptr<sim::TelemetryPublisher> publisher_;
  std::unique_ptr<sim::TelemetryListener> listener_;
  std::mutex queue_mutex_;
  std::vector<sim::RobotState> queue_;
  engine::WakeSignal stop_signal_;
  std::atomic<bool> stop_{false};
  std::thread stepper_;
};

}  // namespace canopy::nav
