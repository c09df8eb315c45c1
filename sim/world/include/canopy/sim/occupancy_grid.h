#pragma once

/// An occupancy grid as ROS's map_server describes one, and the geometry of its cells.
///
/// Cell (0, 0) is the lower-left cell: its corner is at `origin` and cell (cx, cy) covers
/// [origin.x + cx*res, origin.x + (cx+1)*res) × [origin.y + cy*res, ...). Values follow ROS's
/// nav_msgs/OccupancyGrid: 0 free, 100 occupied, 1..99 a probability (scale mode), -1 unknown.

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <vector>

namespace canopy::sim {

/// A cell's integer coordinates.
struct Cell {
  int x = 0;
  int y = 0;
  friend bool operator==(const Cell&, const Cell&) = default;
};

inline constexpr std::int8_t kFree = 0;
inline constexpr std::int8_t kOccupied = 100;
inline constexpr std::int8_t kUnknown = -1;

class OccupancyGrid {
 public:
  OccupancyGrid() = default;
  /// A grid of `width` × `height` cells, all `fill`.
  OccupancyGrid(int width, int height, double resolution, Eigen::Vector2d origin,
                std::int8_t fill = kFree);

  int width() const { return width_; }
  int height() const { return height_; }
  double resolution() const { return resolution_; }
  const Eigen::Vector2d& origin() const { return origin_; }

  bool inside(Cell c) const { return c.x >= 0 && c.y >= 0 && c.x < width_ && c.y < height_; }
  std::int8_t value(Cell c) const { return values_[index(c)]; }
  void setValue(Cell c, std::int8_t v) { values_[index(c)] = v; }
  /// Free cells only are traversable; outside the grid counts as not free.
  bool isFree(Cell c) const { return inside(c) && values_[index(c)] == kFree; }

  /// The cell containing world point `p` (may be outside the grid).
  Cell cellAt(const Eigen::Vector2d& p) const;
  Eigen::Vector2d cellCenter(Cell c) const;

  const std::vector<std::int8_t>& values() const { return values_; }

 private:
  std::size_t index(Cell c) const {
    return static_cast<std::size_t>(c.y) * static_cast<std::size_t>(width_) +
           static_cast<std::size_t>(c.x);
  }
  int width_ = 0;
  int height_ = 0;
  double resolution_ = 0.05;
  Eigen::Vector2d origin_ = Eigen::Vector2d::Zero();
  std::vector<std::int8_t> values_;
};

}  // namespace canopy::sim
