#pragma once

/// The world file (YAML, docs/simulator.md): the map, the simulation's parameters and every
/// robot's start, dock, radius, limits and battery. loadWorld throws WorldError naming the file
/// and the key for every problem, unknown keys included.

#include <map>
#include <stdexcept>
#include <string>

#include "canopy/sim/occupancy_grid.h"
#include "canopy/sim/scenario.h"

namespace canopy::sim {

class WorldError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// x, y in metres, yaw in radians.
struct Pose {
  double x = 0.0;
  double y = 0.0;
  double yaw = 0.0;
  Eigen::Vector2d position() const { return {x, y}; }
};

struct DriveLimits {
  double max_speed = 0.5;       ///< m/s forward; reverse is limited to half of it.
  double max_accel = 1.0;       ///< m/s².
  double max_turn_rate = 2.0;   ///< rad/s.
  double max_turn_accel = 4.0;  ///< rad/s².
};

struct BatteryConfig {
  double level = 1.0;  ///< Initial charge, 0 to 1.
  double drain_per_metre = 0.002;
  double drain_per_second = 0.0005;
  double charge_per_second = 0.02;
  double dock_tolerance = 0.15;  ///< Metres from the dock that count as docked.
};

struct RobotConfig {
  std::string name;
  Pose start;
  Pose dock;
  double radius = 0.2;
  DriveLimits limits;
  BatteryConfig battery;
};

struct WorldConfig {
  std::string path;      ///< The world file.
  std::string map_path;  ///< Resolved against the world file's folder.
  OccupancyGrid map;
  std::string scenario_path;  ///< Empty: none.
  Scenario scenario;
  std::uint32_t seed = 1;
  double step = 0.01;             ///< Physics step, simulated seconds.
  double telemetry_period = 0.1;  ///< Simulated seconds.
  double sensor_range = 2.0;      ///< Metres.
  double planning_time = 1.0;     ///< Wall-clock seconds per plan.
  /// OMPL iterations per plan; when not 0, they bound planning instead of `planning_time`, so a
  /// plan depends on the seed alone, not on the machine's speed (`canopy test` sets it).
  std::uint32_t planning_iterations = 0;
  /// Metres kept free beyond the radius when planning, so a follower cutting a corner of its
  /// path does not touch the obstacle the path goes round.
  double clearance = 0.05;
  /// Simulated seconds after which a silent robot is forgotten: long enough that a loaded machine
  /// running many times faster than real time does not drop a live robot between two samples.
  double stale_after = 5.0;
  /// Metres: the side of the telemetry regions (telemetry.h); a robot hears the robots within
  /// `telemetry_cell - 1` metres of it for sure. 0: no regions, every robot hears every robot.
  double telemetry_cell = 4.0;
  std::map<std::string, RobotConfig, std::less<>> robots;

  const RobotConfig& robot(std::string_view name) const;  ///< Throws WorldError.
};

/// Reads the world file, its map and its scenario (`scenario_override`, when not empty,
/// replaces the file's own `scenario`). Throws WorldError for the first problem of the files'
/// form, and DiagnosticError (diagnostics.h) with every error of the scenario against the
/// world's robots (checkScenario, scenario_check.h). `planner`, when given, is the fleet's
/// planner, which the scenario may switch off and on as well.
WorldConfig loadWorld(const std::string& path, const std::string& scenario_override = {},
                      const std::string& planner = {});

}  // namespace canopy::sim
