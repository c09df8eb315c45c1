#pragma once

/// A battery that drains with the distance driven and with time, and charges at the dock.

#include "canopy/sim/world.h"

namespace canopy::sim {

class Battery {
 public:
  explicit Battery(BatteryConfig config) : config_(config), level_(config.level) {}
  double level() const { return level_; }
  void setLevel(double level);
  bool charging() const { return charging_; }
  /// One step: `distance` metres driven in `dt` seconds, docked or not. Clamped to [0, 1].
  void update(double distance, double dt, bool docked);

 private:
  BatteryConfig config_;
  double level_;
  bool charging_ = false;
};

}  // namespace canopy::sim
