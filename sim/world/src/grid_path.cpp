#include "canopy/sim/grid_path.h"

#include <cmath>
#include <cstdlib>
#include <limits>
#include <queue>

namespace canopy::sim {

bool forEachCellOnSegment(const Costmap& map, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                          const std::function<bool(Cell)>& visit) {
  const double res = map.resolution();
  const Cell end = map.cellAt(b);
  Cell c = map.cellAt(a);
  if (!visit(c)) return false;
  const Eigen::Vector2d d = b - a;
  const int sx = d.x() > 0 ? 1 : (d.x() < 0 ? -1 : 0);
  const int sy = d.y() > 0 ? 1 : (d.y() < 0 ? -1 : 0);
  constexpr double kInf = std::numeric_limits<double>::infinity();
  // Parameter t in [0, 1] along a->b at which the segment crosses the next vertical/horizontal
  // grid line.
  const auto first_crossing = [&](int cell, int step, double from, double delta, double origin) {
    if (step == 0) return kInf;
    const double line = origin + res * (cell + (step > 0 ? 1 : 0));
    return (line - from) / delta;
  };
  double t_x = first_crossing(c.x, sx, a.x(), d.x(), map.origin().x());
  double t_y = first_crossing(c.y, sy, a.y(), d.y(), map.origin().y());
  const double dt_x = sx == 0 ? kInf : res / std::abs(d.x());
  const double dt_y = sy == 0 ? kInf : res / std::abs(d.y());
  // Each step moves one cell along x, along y, or both through a corner; the remaining steps
  // are known, so rounding can never walk past the end cell.
  int left_x = std::abs(end.x - c.x), left_y = std::abs(end.y - c.y);
  constexpr double kCornerEps = 1e-9;
  while (left_x > 0 || left_y > 0) {
    const bool corner = left_x > 0 && left_y > 0 && std::abs(t_x - t_y) <= kCornerEps;
    if (corner) {
      // Through a grid corner exactly: both cells beside it count as touched.
      if (!visit({c.x + sx, c.y}) || !visit({c.x, c.y + sy})) return false;
      c.x += sx;
      c.y += sy;
      t_x += dt_x;
      t_y += dt_y;
      --left_x;
      --left_y;
    } else if (left_y == 0 || (left_x > 0 && t_x < t_y)) {
      c.x += sx;
      t_x += dt_x;
      --left_x;
    } else {
      c.y += sy;
      t_y += dt_y;
      --left_y;
    }
    if (!visit(c)) return false;
  }
  return true;
}

bool segmentClear(const Costmap& map, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return forEachCellOnSegment(map, a, b, [&](Cell c) { return !map.blocked(c); });
}

bool pathClear(const Costmap& map, const std::vector<Eigen::Vector2d>& points) {
  if (points.empty()) return false;
  if (points.size() == 1) return !map.blockedAt(points.front());
  for (std::size_t i = 0; i + 1 < points.size(); ++i) {
    if (!segmentClear(map, points[i], points[i + 1])) return false;
  }
  return true;
}

std::vector<Eigen::Vector2d> gridSearch(const Costmap& map, const Eigen::Vector2d& a,
                                        const Eigen::Vector2d& b) {
  const Cell start = map.cellAt(a), goal = map.cellAt(b);
  if (map.blocked(start) || map.blocked(goal)) return {};
  const auto w = static_cast<std::size_t>(map.width());
  const auto index = [w](Cell c) {
    return static_cast<std::size_t>(c.y) * w + static_cast<std::size_t>(c.x);
  };
  const std::size_t n = w * static_cast<std::size_t>(map.height());
  std::vector<double> cost(n, std::numeric_limits<double>::infinity());
  std::vector<std::int64_t> parent(n, -1);
  const auto heuristic = [&](Cell c) {
    const int dx = std::abs(c.x - goal.x), dy = std::abs(c.y - goal.y);
    return std::max(dx, dy) + (std::sqrt(2.0) - 1.0) * std::min(dx, dy);
  };
  using Entry = std::pair<double, std::size_t>;  // (f, index); ties broken by index
  std::priority_queue<Entry, std::vector<Entry>, std::greater<>> open;
  cost[index(start)] = 0.0;
  open.push({heuristic(start), index(start)});
  while (!open.empty()) {
    const auto [f, i] = open.top();
    open.pop();
    const Cell c{static_cast<int>(i % w), static_cast<int>(i / w)};
    if (c == goal) break;
    if (f > cost[i] + heuristic(c) + 1e-9) continue;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        if (dx == 0 && dy == 0) continue;
        const Cell next{c.x + dx, c.y + dy};
        if (map.blocked(next)) continue;
        // A diagonal step touches both cells beside the corner it passes through.
        if (dx != 0 && dy != 0 && (map.blocked({c.x + dx, c.y}) || map.blocked({c.x, c.y + dy}))) {
          continue;
        }
        const double step = (dx != 0 && dy != 0) ? std::sqrt(2.0) : 1.0;
        const std::size_t j = index(next);
        if (cost[i] + step < cost[j] - 1e-12) {
          cost[j] = cost[i] + step;
          parent[j] = static_cast<std::int64_t>(i);
          open.push({cost[j] + heuristic(next), j});
        }
      }
    }
  }
  if (!std::isfinite(cost[index(goal)])) return {};
  std::vector<Eigen::Vector2d> reversed{b};
  for (std::int64_t i = parent[index(goal)]; i >= 0 && static_cast<std::size_t>(i) != index(start);
       i = parent[static_cast<std::size_t>(i)]) {
    const auto u = static_cast<std::size_t>(i);
    reversed.push_back(map.cellCenter({static_cast<int>(u % w), static_cast<int>(u / w)}));
  }
  reversed.push_back(a);
  return {reversed.rbegin(), reversed.rend()};
}

std::vector<Eigen::Vector2d> shortcut(const Costmap& map,
                                      const std::vector<Eigen::Vector2d>& points) {
  if (points.size() <= 2) return points;
  std::vector<Eigen::Vector2d> out{points.front()};
  std::size_t i = 0;
  while (i + 1 < points.size()) {
    // The furthest point still in straight sight: a detour the sampler took is cut whole,
    // even when a nearer point is out of sight.
    std::size_t next = i + 1;
    for (std::size_t j = points.size() - 1; j > i + 1; --j) {
      if (segmentClear(map, points[i], points[j])) {
        next = j;
        break;
      }
    }
    out.push_back(points[next]);
    i = next;
  }
  return out;
}

}  // namespace canopy::sim
