#include "canopy/sim/obstacle.h"

#include <algorithm>
#include <cmath>

namespace canopy::sim {

namespace {

/// Distance between two axis-aligned boxes (0 when they overlap).
double boxGap(const Eigen::Vector2d& alo, const Eigen::Vector2d& ahi, const Eigen::Vector2d& blo,
              const Eigen::Vector2d& bhi) {
  const double dx = std::max({0.0, blo.x() - ahi.x(), alo.x() - bhi.x()});
  const double dy = std::max({0.0, blo.y() - ahi.y(), alo.y() - bhi.y()});
  return std::hypot(dx, dy);
}

}  // namespace

double Obstacle::distanceTo(const Eigen::Vector2d& p) const {
  if (shape == Shape::Disc) return std::max(0.0, (p - center).norm() - radius);
  return boxGap(p, p, min, max);
}

double Obstacle::distanceToBox(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi) const {
  if (shape == Shape::Rect) return boxGap(lo, hi, min, max);
  const Eigen::Vector2d nearest = center.cwiseMax(lo).cwiseMin(hi);
  return std::max(0.0, (nearest - center).norm() - radius);
}

}  // namespace canopy::sim
