#include "canopy/sim/occupancy_grid.h"

#include <cmath>

namespace canopy::sim {

OccupancyGrid::OccupancyGrid(int width, int height, double resolution, Eigen::Vector2d origin,
                             std::int8_t fill)
    : width_(width),
      height_(height),
      resolution_(resolution),
      origin_(std::move(origin)),
      values_(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), fill) {}

Cell OccupancyGrid::cellAt(const Eigen::Vector2d& p) const {
  return {static_cast<int>(std::floor((p.x() - origin_.x()) / resolution_)),
          static_cast<int>(std::floor((p.y() - origin_.y()) / resolution_))};
}

Eigen::Vector2d OccupancyGrid::cellCenter(Cell c) const {
  return origin_ + resolution_ * Eigen::Vector2d(c.x + 0.5, c.y + 0.5);
}

}  // namespace canopy::sim
