#pragma once

/// A fleet program run in one process on virtual time, for `canopy test`. Every host's tree of
/// a compiled bundle runs here, joined by the in-process action channels (transport/in_process.h:
/// the protocol's rules, commands, replies, cancel, lease expiry and rejoin). The robots are the
/// simulator's (sim/world), their navigation nodes the `canopy_nav_sim` plugin's, and the run
/// report is `canopy sim`'s (sim_launcher/run_report.h).
///
/// Time is virtual: a discrete-event loop jumps straight to the next instant anything is due (a
/// host's periodic tick, a timer node's deadline, a wake-up, a scenario's power switch, a lease
/// running out) and never sleeps. Everything happens on the calling thread in one fixed order,
/// and planning is bounded by OMPL iterations with a seeded generator, so one program, world,
/// scenario and seed give the same run, byte for byte, whatever the machine's load.
///
/// The model (docs/testing.md, "How a test runs"):
/// - At an instant the simulators step up to it first (in robot name order) and the robots'
///   states reach every other robot at once; then each host due ticks (robots by name, then the
///   planner).
/// - A host woken during an instant (a reply, a finished plan) ticks `latency` later: the
///   network's delay, and what keeps two hosts from answering each other for ever in no time.
/// - A power cut stops the robot where it is and removes its host at once; its body stays in the
///   world, seen by the others only with their range sensors. The planner's clients of its
///   channels fail one channel lease (the bundle's liveliness lease, simulated time) later.
///   power_on starts a new life of the host (a new transition log, `<host>.<life>.trace`) on the
///   same robot, at the pose and with the battery it had, and new server endpoints.
/// - A scenario's `network` events (loss bursts) put the channels of the robots they name on a
///   lossy link (transport::ChannelLink): a dropped message is repaired at the next 100 ms
///   heartbeat, so loss is delay; the planner loses a robot whose presence beats and writers'
///   liveliness got nothing through for a lease (docs/testing.md, "Loss bursts"). The drops come
///   from a generator seeded by the run's seed.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "canopy/engine/registry.h"
#include "canopy/format/status.h"
#include "canopy/format/tree_spec.h"
#include "canopy/sim/robot_state.h"
#include "canopy/sim/scenario.h"
#include "canopy/sim/world.h"

namespace canopy::sim_runner {

using format::Duration;
using format::NodeStatus;

struct FleetRunOptions {
  std::string bundle;   ///< A compiled bundle folder.
  std::string program;  ///< The .task file, for the report.
  std::string world;    ///< The world file.
  /// Replaces the world's scenario when set (a test file's own events).
  std::optional<sim::Scenario> scenario;
  std::string scenario_path;  ///< For the report.
  std::string report_dir;     ///< Exists; the report is written here.
  std::uint32_t seed = 1;     ///< The world's seed: every plan's generator derives from it.
  double duration = 0;        ///< Simulated seconds; the run stops there (0: no limit).
  int laps = 0;               ///< Stop when every robot completed this many laps (0: none).
  /// OMPL's budget per plan (the world file's `planning_iterations` when it sets one).
  std::uint32_t planning_iterations = 20000;
  Duration latency = std::chrono::milliseconds(1);
  /// The node types; must hold std.nav's (the canopy_nav_sim plugin) when the program uses them.
  const engine::NodeRegistry* registry = nullptr;
};

/// Bad input: a bundle or world that does not load, a robot the world does not have.
struct RunError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// What a run tells its listener as it goes (the expectations of a test).
class RunListener {
 public:
  virtual ~RunListener() = default;
  /// A node of `host`'s tree changed status (the record its transition log gets).
  virtual void onTransition(double t, const std::string& host, std::uint32_t node, NodeStatus from,
                            NodeStatus to) {
    (void)t, (void)host, (void)node, (void)from, (void)to;
  }
  /// A robot reached a goal at (x, y): `goal` indexes the patrol's goals, -1 for another pose.
  virtual void onGoalReached(double t, const std::string& robot, int goal, double x, double y) {
    (void)t, (void)robot, (void)goal, (void)x, (void)y;
  }
  virtual void onPower(double t, const std::string& robot, bool on) {
    (void)t, (void)robot, (void)on;
  }
  /// After every instant, once every host due has ticked. Return false to stop the run.
  virtual bool onInstant(double t) {
    (void)t;
    return true;
  }
  /// The run ends at `t`; the trees are still as the last instant left them.
  virtual void onEnd(double t) { (void)t; }
};

class FleetRun {
 public:
  /// Loads the bundle and the world and builds every host's tree. Throws RunError.
  explicit FleetRun(FleetRunOptions options);
  ~FleetRun();
  FleetRun(const FleetRun&) = delete;
  FleetRun& operator=(const FleetRun&) = delete;

  /// Runs until the laps or the duration are reached, the planner's root ends, or the listener
  /// stops it; then writes the report. Returns the stop reason: "laps", "duration",
  /// "planner finished", "test decided" (the listener stopped it). Call once.
  std::string run(RunListener* listener = nullptr);

  double now() const;
  /// The hosts, robots first (by name), then the planner.
  std::vector<std::string> hosts() const;
  std::vector<std::string> robots() const;
  /// The tree spec of `host` (as loaded from the bundle), or null.
  const format::TreeSpec* tree(const std::string& host) const;
  /// The paths of `host`'s tree's nodes, by index (as transition logs and `canopy trace` name
  /// them).
  std::vector<std::string> nodePaths(const std::string& host) const;
  /// The channels of the planner's action clients, an open type's once per robot that joins.
  std::vector<std::string> clientChannels() const;
  /// The laps `robot` has completed.
  int lapsOf(const std::string& robot) const;
  /// The status of node `node` of `host`'s live tree; Idle while the host is powered off.
  NodeStatus status(const std::string& host, std::uint32_t node) const;
  /// Every robot's body now: its latest state (also a powered-off one's, which lies where it
  /// stopped).
  std::vector<sim::RobotState> bodies() const;
  const std::vector<format::Pose2D>& goals() const;
  const sim::WorldConfig& world() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace canopy::sim_runner
