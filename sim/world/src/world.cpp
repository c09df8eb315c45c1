#include "canopy/sim/world.h"

#include <cmath>
#include <filesystem>

#include "canopy/sim/costmap.h"
#include "canopy/sim/map_loader.h"
#include "canopy/sim/scenario_check.h"
#include "yaml_util.h"

namespace canopy::sim {

namespace {

using Reader = detail::YamlReader<WorldError>;

std::string resolve(const std::string& world_path, const std::string& relative) {
  const std::filesystem::path p(relative);
  if (p.is_absolute()) return relative;
  return (std::filesystem::path(world_path).parent_path() / p).lexically_normal().string();
}

Pose readPose(const Reader& r, const YAML::Node& node, const std::string& key) {
  const Eigen::VectorXd v = r.numbers(node, key, 3);
  if (!v.allFinite()) r.fail(key, "must be finite");
  return {v[0], v[1], v[2]};
}

double positive(const Reader& r, const YAML::Node& parent, const std::string& prefix,
                const char* key, double fallback) {
  const double v = r.number(parent, prefix, key, fallback);
  if (!(v > 0.0) || !std::isfinite(v)) r.fail(Reader::join(prefix, key), "must be > 0");
  return v;
}

double nonNegative(const Reader& r, const YAML::Node& parent, const std::string& prefix,
                   const char* key, double fallback) {
  const double v = r.number(parent, prefix, key, fallback);
  if (!(v >= 0.0) || !std::isfinite(v)) r.fail(Reader::join(prefix, key), "must be >= 0");
  return v;
}

/// Fills the fields a robot or `defaults` may give; `base` holds the values so far.
RobotConfig readRobotFields(const Reader& r, const YAML::Node& node, const std::string& key,
                            RobotConfig base, bool allow_poses) {
  r.requireMap(node, key);
  if (allow_poses) {
    r.onlyKeys(node, key,
               {"start", "dock", "radius", "max_speed", "max_accel", "max_turn_rate",
                "max_turn_accel", "battery"});
  } else {
    r.onlyKeys(node, key,
               {"radius", "max_speed", "max_accel", "max_turn_rate", "max_turn_accel", "battery"});
  }
  base.radius = positive(r, node, key, "radius", base.radius);
  base.limits.max_speed = positive(r, node, key, "max_speed", base.limits.max_speed);
  base.limits.max_accel = positive(r, node, key, "max_accel", base.limits.max_accel);
  base.limits.max_turn_rate = positive(r, node, key, "max_turn_rate", base.limits.max_turn_rate);
  base.limits.max_turn_accel = positive(r, node, key, "max_turn_accel", base.limits.max_turn_accel);
  if (const YAML::Node b = node["battery"]) {
    const std::string bkey = key + ".battery";
    r.requireMap(b, bkey);
    r.onlyKeys(
        b, bkey,
        {"level", "drain_per_metre", "drain_per_second", "charge_per_second", "dock_tolerance"});
    BatteryConfig& c = base.battery;
    c.level = r.number(b, bkey, "level", c.level);
    if (!(c.level >= 0.0 && c.level <= 1.0)) r.fail(bkey + ".level", "must be between 0 and 1");
    c.drain_per_metre = nonNegative(r, b, bkey, "drain_per_metre", c.drain_per_metre);
    c.drain_per_second = nonNegative(r, b, bkey, "drain_per_second", c.drain_per_second);
    c.charge_per_second = nonNegative(r, b, bkey, "charge_per_second", c.charge_per_second);
    c.dock_tolerance = positive(r, b, bkey, "dock_tolerance", c.dock_tolerance);
  }
  return base;
}

void checkPoseFree(const Reader& r, const WorldConfig& w, const RobotConfig& robot,
                   const Pose& pose, const std::string& key) {
  const Costmap costmap(w.map, robot.radius);
  if (costmap.blockedAt(pose.position())) {
    r.fail(key, fmt::format("({:.2f}, {:.2f}) is outside the map, in an obstacle or closer than "
                            "the radius {:.2f} to one",
                            pose.x, pose.y, robot.radius));
  }
}

}  // namespace

const RobotConfig& WorldConfig::robot(std::string_view name) const {
  const auto it = robots.find(name);
  if (it == robots.end()) {
    throw WorldError(fmt::format("{}: robots: no robot '{}'", path, name));
  }
  return it->second;
}

WorldConfig loadWorld(const std::string& path, const std::string& scenario_override,
                      const std::string& planner) {
  const Reader r(path);
  const YAML::Node root = r.loadFile();
  if (!root.IsMap()) r.fail("", "not a world file (expected a mapping)");
  r.onlyKeys(
      root, "",
      {"map", "scenario", "seed", "step", "telemetry_period", "sensor_range", "planning_time",
       "planning_iterations", "clearance", "stale_after", "telemetry_cell", "defaults", "robots"});
  WorldConfig w;
  w.path = path;
  if (!root["map"]) r.fail("map", "missing");
  w.map_path = resolve(path, r.text(root["map"], "map"));
  try {
    w.map = loadMap(w.map_path);
  } catch (const MapError& e) {
    r.fail("map", e.what());
  }
  const double seed = r.number(root, "", "seed", 1);
  if (seed < 0 || seed > 4294967295.0 || seed != std::floor(seed)) {
    r.fail("seed", "must be an integer from 0 to 2^32-1");
  }
  w.seed = static_cast<std::uint32_t>(seed);
  w.step = positive(r, root, "", "step", w.step);
  if (w.step > 0.1) r.fail("step", "must be at most 0.1 s");
  w.telemetry_period = positive(r, root, "", "telemetry_period", w.telemetry_period);
  w.sensor_range = positive(r, root, "", "sensor_range", w.sensor_range);
  w.planning_time = positive(r, root, "", "planning_time", w.planning_time);
  const double iterations = r.number(root, "", "planning_iterations", 0);
  if (iterations < 0 || iterations > 1e9 || iterations != std::floor(iterations)) {
    r.fail("planning_iterations", "must be an integer from 0 to 10^9");
  }
  w.planning_iterations = static_cast<std::uint32_t>(iterations);
  w.clearance = nonNegative(r, root, "", "clearance", w.clearance);
  w.stale_after = positive(r, root, "", "stale_after", w.stale_after);
  w.telemetry_cell = nonNegative(r, root, "", "telemetry_cell", w.telemetry_cell);
  // Below 2 m the regions' sure range (the cell less 1 m of hysteresis) is less than the metre
  // a robot needs to see the others in its way.
  if (w.telemetry_cell > 0 && w.telemetry_cell < 2.0) r.fail("telemetry_cell", "must be 0 or >= 2");

  RobotConfig defaults;
  if (const YAML::Node d = root["defaults"]) {
    defaults = readRobotFields(r, d, "defaults", defaults, false);
  }
  const YAML::Node robots = root["robots"];
  if (!robots || !robots.IsMap() || robots.size() == 0) {
    r.fail("robots", "must map robot names to their settings");
  }
  for (const auto& entry : robots) {
    const std::string name = entry.first.as<std::string>();
    const std::string key = "robots." + name;
    RobotConfig robot = readRobotFields(r, entry.second, key, defaults, true);
    robot.name = name;
    if (!entry.second["start"]) r.fail(key + ".start", "missing");
    robot.start = readPose(r, entry.second["start"], key + ".start");
    robot.dock =
        entry.second["dock"] ? readPose(r, entry.second["dock"], key + ".dock") : robot.start;
    checkPoseFree(r, w, robot, robot.start, key + ".start");
    checkPoseFree(r, w, robot, robot.dock, key + ".dock");
    w.robots.emplace(name, std::move(robot));
  }

  if (!scenario_override.empty()) {
    w.scenario_path = scenario_override;
  } else if (root["scenario"]) {
    w.scenario_path = resolve(path, r.text(root["scenario"], "scenario"));
  }
  if (!w.scenario_path.empty()) {
    try {
      w.scenario = loadScenario(w.scenario_path);
    } catch (const ScenarioError& e) {
      r.fail("scenario", e.what());
    }
    // The run's end is not known here: its warnings are the caller's (checkScenario).
    std::vector<Diagnostic> problems = checkScenario(w, w.scenario, kNoRunEnd, planner);
    if (errorCount(problems) > 0) throw DiagnosticError(std::move(problems));
  }
  return w;
}

}  // namespace canopy::sim
