#pragma once

/// Exact checks of straight segments against a costmap: a supercover traversal visits every
/// cell a segment touches, including both cells beside a grid corner it passes through exactly.
/// The planner uses this, independently of OMPL's sampling motion validator, to make sure no
/// returned path cuts an obstacle's corner.

#include <functional>
#include <vector>

#include "canopy/sim/costmap.h"

namespace canopy::sim {

/// Calls `visit` for every cell the segment a→b touches (in order from a); stops early and
/// returns false when `visit` returns false.
bool forEachCellOnSegment(const Costmap& map, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                          const std::function<bool(Cell)>& visit);
/// True when no cell the segment touches is blocked.
bool segmentClear(const Costmap& map, const Eigen::Vector2d& a, const Eigen::Vector2d& b);
/// True when every segment of `points` is clear (and a single point's cell is free).
bool pathClear(const Costmap& map, const std::vector<Eigen::Vector2d>& points);

/// A shortest 8-connected grid path from a's cell to b's cell (diagonal steps only when both
/// side cells are free), as cell centres with a and b themselves at the ends; empty when none.
std::vector<Eigen::Vector2d> gridSearch(const Costmap& map, const Eigen::Vector2d& a,
                                        const Eigen::Vector2d& b);
/// Removes points while the shortcut stays clear: from each point, straight to the furthest
/// point it has a clear segment to.
std::vector<Eigen::Vector2d> shortcut(const Costmap& map,
                                      const std::vector<Eigen::Vector2d>& points);

}  // namespace canopy::sim
