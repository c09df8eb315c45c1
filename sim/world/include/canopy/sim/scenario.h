#pragma once

/// Scenario files (YAML, docs/simulator.md): events at simulated times. The robots apply the
/// world events (obstacles, battery); the launcher reads the parsed list for power_off/power_on.

#include <chrono>
#include <stdexcept>
#include <string>
#include <vector>

#include "canopy/sim/obstacle.h"

namespace canopy::sim {

class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ScenarioEvent {
  enum class Type { ObstacleAdd, ObstacleRemove, Battery, PowerOff, PowerOn };
  std::chrono::nanoseconds at{0};  ///< Simulated time since the clock's origin.
  Type type = Type::ObstacleAdd;
  std::string robot;   ///< Battery, PowerOff, PowerOn.
  Obstacle obstacle;   ///< ObstacleAdd (ObstacleRemove: only obstacle.id).
  double level = 0.0;  ///< Battery.
};

const char* toString(ScenarioEvent::Type type);

struct Scenario {
  std::string path;
  std::vector<ScenarioEvent> events;  ///< Sorted by time, stable.

  /// The obstacles present at simulated time `t` (added at or before t and not removed since).
  std::vector<Obstacle> obstaclesAt(std::chrono::nanoseconds t) const;
};

/// Throws ScenarioError naming the file, the event's index and the problem.
Scenario loadScenario(const std::string& path);
/// The same from YAML text; `name` is used in messages.
Scenario parseScenario(const std::string& text, const std::string& name);

}  // namespace canopy::sim
