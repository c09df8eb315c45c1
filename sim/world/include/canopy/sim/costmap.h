#pragma once

/// A binary costmap: which cells a robot's centre may occupy. Built from an occupancy grid
/// inflated by the robot's radius, exactly for a disc: a cell is blocked when the distance
/// between its square and an obstacle's shape is less than the radius, so a robot whose centre
/// stays in free cells never overlaps an obstacle. Anything not free in the grid (occupied,
/// unknown, a probability) is an obstacle.

#include <cstdint>
#include <vector>

#include "canopy/sim/obstacle.h"
#include "canopy/sim/occupancy_grid.h"

namespace canopy::sim {

class Costmap {
 public:
  Costmap() = default;
  /// The grid's obstacles inflated by `radius` metres.
  Costmap(const OccupancyGrid& grid, double radius);

  int width() const { return width_; }
  int height() const { return height_; }
  double resolution() const { return resolution_; }
  const Eigen::Vector2d& origin() const { return origin_; }
  double radius() const { return radius_; }

  bool inside(Cell c) const { return c.x >= 0 && c.y >= 0 && c.x < width_ && c.y < height_; }
  /// Outside the map counts as blocked.
  bool blocked(Cell c) const { return !inside(c) || blocked_[index(c)] != 0; }
  bool blockedAt(const Eigen::Vector2d& p) const { return blocked(cellAt(p)); }
  Cell cellAt(const Eigen::Vector2d& p) const;
  Eigen::Vector2d cellCenter(Cell c) const;

  /// Blocks every cell within `radius()` of `obstacle` (the obstacle grown by the radius).
  void add(const Obstacle& obstacle);
  /// Blocks every cell within `radius() + disc_radius` of `centre` (another robot).
  void addDisc(const Eigen::Vector2d& centre, double disc_radius);

  std::size_t blockedCount() const;

 private:
  std::size_t index(Cell c) const {
    return static_cast<std::size_t>(c.y) * static_cast<std::size_t>(width_) +
           static_cast<std::size_t>(c.x);
  }
  /// Blocks the cells whose squares come closer than `distance` to `shape`.
  void blockNear(const Obstacle& shape, double distance);

  int width_ = 0;
  int height_ = 0;
  double resolution_ = 0.05;
  Eigen::Vector2d origin_ = Eigen::Vector2d::Zero();
  double radius_ = 0.0;
  std::vector<std::uint8_t> blocked_;
};

}  // namespace canopy::sim
