#pragma once

/// Scenario files (YAML, docs/simulator.md): events at simulated times. The robots apply the
/// world events (obstacles, battery); the launcher reads the parsed list for power_off/power_on.

#include <chrono>
#include <stdexcept>
#include <string>
#include <vector>

#include "canopy/sim/diagnostics.h"
#include "canopy/sim/obstacle.h"

namespace canopy::sim {

class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ScenarioEvent {
  enum class Type { ObstacleAdd, ObstacleRemove, Battery, PowerOff, PowerOn, Network };
  std::chrono::nanoseconds at{0};  ///< Simulated time since the clock's origin.
  Type type = Type::ObstacleAdd;
  std::string robot;   ///< Battery, PowerOff, PowerOn; Network: empty for the whole fleet.
  Obstacle obstacle;   ///< ObstacleAdd (ObstacleRemove: only obstacle.id).
  double level = 0.0;  ///< Battery.
  double loss = 0.0;   ///< Network: the share of messages the link drops, 0 to 1.
  std::chrono::nanoseconds length{0};  ///< Network: how long the burst lasts (`for`).
  /// Where the event's fields are in the file, for diagnostics (line 0 when absent).
  SourceMark at_mark;     ///< Its `at` value.
  SourceMark type_mark;   ///< Its `type` value.
  SourceMark robot_mark;  ///< Its `robot` value.
  SourceMark id_mark;     ///< Its `id` value.
};

const char* toString(ScenarioEvent::Type type);

struct Scenario {
  std::string path;
  std::string source;                 ///< The file's text, for diagnostics' snippets.
  std::vector<ScenarioEvent> events;  ///< Sorted by time, stable.

  /// Line `line` (1-based) of the source, without its end; empty past the end.
  std::string line(int line) const;

  /// The obstacles present at simulated time `t` (added at or before t and not removed since).
  std::vector<Obstacle> obstaclesAt(std::chrono::nanoseconds t) const;
};

/// Throws ScenarioError naming the file, the event's index and the problem. Whether the events
/// make sense against a world (robots, obstacles, power) is checkScenario's (scenario_check.h).
Scenario loadScenario(const std::string& path);
/// The same from YAML text; `name` is used in messages.
Scenario parseScenario(const std::string& text, const std::string& name);

}  // namespace canopy::sim
