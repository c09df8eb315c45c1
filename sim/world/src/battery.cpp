#include "canopy/sim/battery.h"

#include <algorithm>

namespace canopy::sim {

void Battery::setLevel(double level) {
  level_ = std::clamp(level, 0.0, 1.0);
}

void Battery::update(double distance, double dt, bool docked) {
  charging_ = docked && level_ < 1.0;
  level_ -= config_.drain_per_metre * distance + config_.drain_per_second * dt;
  if (docked) level_ += config_.charge_per_second * dt;
  level_ = std::clamp(level_, 0.0, 1.0);
}

}  // namespace canopy::sim
