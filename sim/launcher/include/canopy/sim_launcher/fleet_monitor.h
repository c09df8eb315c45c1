#pragma once

/// What `canopy sim` knows about its robots while they run, built from their telemetry
/// (`/<robot>/sim_state`, docs/simulator.md) and from the launcher's own power switches: each
/// robot's trajectory, the goals it reached and in which order, its laps, its events. The live
/// progress view and the run report both read it. Thread-safe: telemetry arrives on a DDS
/// listener thread while the launcher reads snapshots.

#include <cstdint>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "canopy/format/value.h"

namespace canopy::sim_launcher {

/// One telemetry sample, as the simulator publishes it (the fields the launcher uses).
struct TelemetrySample {
  std::string robot;
  std::int64_t sim_time_ns = 0;
  double x = 0, y = 0, yaw = 0;
  double radius = 0;
  double battery = 0;
  bool charging = false;
  bool has_goal = false;
  double goal_x = 0, goal_y = 0;
  std::string nav_state;
  double distance = 0;
  std::uint32_t event_seq = 0;
  std::string last_event;
  /// The robot's last few events, oldest first (sim::RobotState::recent_events): time, text.
  std::vector<std::pair<std::int64_t, std::string>> recent_events;
};

struct TrajectoryPoint {
  double t = 0;  ///< Simulated seconds.
  double x = 0, y = 0;
  int life = 0;  ///< Which start of the robot's agent (a restart begins a new line).
};

struct RobotEvent {
  double t = 0;  ///< Simulated seconds.
  std::string robot;
  std::string text;
};

struct GoalVisit {
  double t = 0;
  int goal = -1;  ///< Index into the patrol's goals; -1 for a pose that is none of them.
  double x = 0, y = 0;
};

/// Everything known about one robot.
struct RobotRecord {
  std::string name;
  bool seen = false;           ///< At least one sample arrived.
  bool powered = true;         ///< False between a power_off and the next power_on.
  bool restarted = false;      ///< Powered on again; its next sample begins a new life.
  TelemetrySample last;        ///< The newest sample.
  double distance_before = 0;  ///< Metres driven in the lives before this one.
  double distance = 0;         ///< Metres driven over every life.
  int lives = 0;               ///< Agent starts seen in telemetry (a restart resets `distance`).
  int current_goal = -1;       ///< The goal it plans or drives to, or -1.
  std::vector<TrajectoryPoint> trajectory;
  std::vector<GoalVisit> visits;
  int laps = 0;
  std::vector<int> lap_progress;  ///< Goals reached since the current lap began.
  /// How far behind the shared clock samples arrive (simulated seconds): an agent that cannot
  /// keep up with --speed falls behind.
  std::uint64_t samples = 0;
  double lag_sum = 0, lag_max = 0;
};

class FleetMonitor {
 public:
  /// `goals`: the patrol's goals (a lap is reaching every one of them once); may be empty.
  FleetMonitor(std::vector<std::string> robots, std::vector<format::Pose2D> goals,
               double goal_tolerance = 0.3);

  /// A telemetry sample arrived (any thread) at simulated time `received` of the launcher's
  /// clock (NaN: unknown). Samples of robots not in the list are ignored.
  void add(const TelemetrySample& sample,
           double received = std::numeric_limits<double>::quiet_NaN());
  /// The launcher switched a robot (or the planner) off or on; `t` in simulated seconds;
  /// `where`, when known, the pose its body stopped at or starts from: the event reads
  /// `power_off at (4.18, 5.00)`. Both runners say it so (canopy sim, canopy test).
  void setPowered(const std::string& robot, bool powered, double t,
                  std::optional<format::Pose2D> where = std::nullopt);
  /// An event of the launcher's own (a power switch, the stop) for the event log.
  void note(const std::string& robot, double t, std::string text);

  /// The fewest laps any robot has completed (0 with no robots).
  int minLaps() const;
  /// The laps `robot` has completed (0 for a robot not in the list).
  int laps(const std::string& robot) const;
  /// Whether every robot has sent at least one sample.
  bool allSeen() const;
  /// A copy of the records, in the order of the robot list.
  std::vector<RobotRecord> snapshot() const;
  /// The event log so far, by time.
  std::vector<RobotEvent> events() const;
  const std::vector<format::Pose2D>& goals() const { return goals_; }
  /// The goal index within tolerance of (x, y), or -1.
  int goalAt(double x, double y) const;

 private:
  void addVisit(RobotRecord& r, double t, double x, double y);

  std::vector<std::string> order_;
  std::vector<format::Pose2D> goals_;
  double tolerance_;
  mutable std::mutex mutex_;
  std::map<std::string, RobotRecord, std::less<>> robots_;
  std::vector<RobotEvent> events_;
};

/// Parses the position out of a `goal_reached (9.00, 1.00)` event; false for other events.
bool parseGoalReached(const std::string& event, double& x, double& y);

}  // namespace canopy::sim_launcher
