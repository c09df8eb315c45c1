#include "canopy/sim/costmap.h"

#include <algorithm>
#include <cmath>

namespace canopy::sim {

Costmap::Costmap(const OccupancyGrid& grid, double radius)
    : width_(grid.width()),
      height_(grid.height()),
      resolution_(grid.resolution()),
      origin_(grid.origin()),
      radius_(radius),
      blocked_(static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_), 0) {
  // Two cells (dx, dy) apart have squares max(0, |d| - 1) cells apart on each axis: the kernel
  // of offsets closer than the radius is the same for every obstacle cell.
  const int reach = static_cast<int>(std::ceil(radius / resolution_)) + 1;
  std::vector<Cell> kernel;
  for (int dy = -reach; dy <= reach; ++dy) {
    for (int dx = -reach; dx <= reach; ++dx) {
      const double gx = std::max(0, std::abs(dx) - 1) * resolution_;
      const double gy = std::max(0, std::abs(dy) - 1) * resolution_;
      if (std::hypot(gx, gy) < radius) kernel.push_back({dx, dy});
    }
  }
  kernel.push_back({0, 0});
  for (int y = 0; y < height_; ++y) {
    for (int x = 0; x < width_; ++x) {
      if (grid.isFree({x, y})) continue;
      // An obstacle cell whose neighbours are all obstacles adds nothing its neighbours do not.
      bool interior = true;
      for (const Cell n : {Cell{x - 1, y}, Cell{x + 1, y}, Cell{x, y - 1}, Cell{x, y + 1}}) {
        interior = interior && grid.inside(n) && !grid.isFree(n);
      }
      if (interior) {
        blocked_[index({x, y})] = 1;
        continue;
      }
      for (const Cell k : kernel) {
        const Cell c{x + k.x, y + k.y};
        if (inside(c)) blocked_[index(c)] = 1;
      }
    }
  }
}

Cell Costmap::cellAt(const Eigen::Vector2d& p) const {
  return {static_cast<int>(std::floor((p.x() - origin_.x()) / resolution_)),
          static_cast<int>(std::floor((p.y() - origin_.y()) / resolution_))};
}

Eigen::Vector2d Costmap::cellCenter(Cell c) const {
  return origin_ + resolution_ * Eigen::Vector2d(c.x + 0.5, c.y + 0.5);
}

void Costmap::add(const Obstacle& obstacle) {
  blockNear(obstacle, radius_);
}

void Costmap::addDisc(const Eigen::Vector2d& centre, double disc_radius) {
  Obstacle disc;
  disc.shape = Obstacle::Shape::Disc;
  disc.center = centre;
  disc.radius = disc_radius;
  blockNear(disc, radius_);
}

void Costmap::blockNear(const Obstacle& shape, double distance) {
  Eigen::Vector2d lo, hi;
  if (shape.shape == Obstacle::Shape::Rect) {
    lo = shape.min;
    hi = shape.max;
  } else {
    lo = shape.center.array() - shape.radius;
    hi = shape.center.array() + shape.radius;
  }
  const Eigen::Vector2d margin = Eigen::Vector2d::Constant(distance + resolution_);
  const Cell a = cellAt(lo - margin), b = cellAt(hi + margin);
  for (int y = std::max(0, a.y); y <= std::min(height_ - 1, b.y); ++y) {
    for (int x = std::max(0, a.x); x <= std::min(width_ - 1, b.x); ++x) {
      const Eigen::Vector2d cell_lo = origin_ + resolution_ * Eigen::Vector2d(x, y);
      const Eigen::Vector2d cell_hi = cell_lo + Eigen::Vector2d::Constant(resolution_);
      const double gap = shape.distanceToBox(cell_lo, cell_hi);
      if (gap < distance || gap == 0.0) blocked_[index({x, y})] = 1;
    }
  }
}

std::size_t Costmap::blockedCount() const {
  return static_cast<std::size_t>(std::count(blocked_.begin(), blocked_.end(), 1));
}

}  // namespace canopy::sim
