#pragma once

/// A scenario obstacle's shape in world coordinates: an axis-aligned rectangle or a disc.

#include <Eigen/Core>
#include <string>

namespace canopy::sim {

struct Obstacle {
  enum class Shape { Rect, Disc };
  std::string id;
  Shape shape = Shape::Rect;
  Eigen::Vector2d min = Eigen::Vector2d::Zero();     ///< Rect: lower-left corner.
  Eigen::Vector2d max = Eigen::Vector2d::Zero();     ///< Rect: upper-right corner.
  Eigen::Vector2d center = Eigen::Vector2d::Zero();  ///< Disc.
  double radius = 0.0;                               ///< Disc.

  /// Distance from `p` to the shape (0 inside).
  double distanceTo(const Eigen::Vector2d& p) const;
  /// Distance between the shape and the axis-aligned square [lo, hi] (0 if they overlap).
  double distanceToBox(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi) const;
};

}  // namespace canopy::sim
