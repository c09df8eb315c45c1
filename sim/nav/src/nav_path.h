#pragma once

/// The std.nav `Path` type as the navigation nodes pass it through the blackboard: the planned
/// points from the robot to the goal, and the goal pose itself.

#include <Eigen/Core>
#include <vector>

#include "canopy/format/value.h"

namespace canopy::sim {

struct NavPath {
  std::vector<Eigen::Vector2d> points;
  canopy::format::Pose2D goal;
};

}  // namespace canopy::sim

CANOPY_OPAQUE_TYPE(canopy::sim::NavPath, "Path");
