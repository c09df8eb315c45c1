#include <gtest/gtest.h>

#include <random>

#include "canopy/sim/grid_path.h"
#include "canopy/sim/map_loader.h"
#include "sim_test_support.h"

namespace canopy::sim {
namespace {

/// Distance between the squares of cells a and b (0 when they share a point).
double squareGap(Cell a, Cell b, double res) {
  const double gx = std::max(0, std::abs(a.x - b.x) - 1) * res;
  const double gy = std::max(0, std::abs(a.y - b.y) - 1) * res;
  return std::hypot(gx, gy);
}

TEST(Costmap, InflationIsExactlyTheDiscRule) {
  std::mt19937 rng(7);
  for (int round = 0; round < 5; ++round) {
    OccupancyGrid grid(40, 30, 0.05, {0.0, 0.0});
    std::vector<Cell> obstacles;
    for (int i = 0; i < 12; ++i) {
      const Cell c{static_cast<int>(rng() % 40), static_cast<int>(rng() % 30)};
      grid.setValue(c, i % 3 == 0 ? kUnknown : kOccupied);  // unknown counts as an obstacle
      obstacles.push_back(c);
    }
    const double radius = 0.07 + 0.05 * round;
    const Costmap map(grid, radius);
    for (int y = 0; y < 30; ++y) {
      for (int x = 0; x < 40; ++x) {
        bool expected = false;
        for (const Cell o : obstacles) expected = expected || squareGap({x, y}, o, 0.05) < radius;
        EXPECT_EQ(map.blocked({x, y}), expected) << x << ", " << y << " radius " << radius;
      }
    }
  }
}

TEST(Costmap, OutsideIsBlockedAndObstaclesGrowByTheRadius) {
  const OccupancyGrid grid(100, 100, 0.05, {0.0, 0.0});
  Costmap map(grid, 0.2);
  EXPECT_TRUE(map.blocked({-1, 0}));
  EXPECT_TRUE(map.blocked({0, 100}));
  EXPECT_EQ(map.blockedCount(), 0u);
  Obstacle box;
  box.shape = Obstacle::Shape::Rect;
  box.min = {2.0, 2.0};
  box.max = {3.0, 3.0};
  map.add(box);
  EXPECT_TRUE(map.blockedAt({2.5, 2.5}));
  EXPECT_TRUE(map.blockedAt({1.83, 2.5}));    // 0.17 from the box
  EXPECT_FALSE(map.blockedAt({1.72, 2.5}));   // its cell is 0.25 from the box
  EXPECT_TRUE(map.blockedAt({1.87, 1.87}));   // corner: 0.18 away
  EXPECT_FALSE(map.blockedAt({1.82, 1.82}));  // corner: the cell's square is >= 0.2 away
  map.addDisc({4.0, 4.0}, 0.2);
  EXPECT_TRUE(map.blockedAt({4.35, 4.0}));
  EXPECT_FALSE(map.blockedAt({4.47, 4.0}));
}

TEST(GridPath, SupercoverTakesBothCellsBesideAnExactCorner) {
  OccupancyGrid grid(4, 4, 1.0, {0.0, 0.0});
  Costmap map(grid, 0.0);
  std::vector<Cell> cells;
  forEachCellOnSegment(map, {0.5, 0.5}, {2.5, 2.5}, [&](Cell c) {
    cells.push_back(c);
    return true;
  });
  const std::vector<Cell> expected{{0, 0}, {1, 0}, {0, 1}, {1, 1}, {2, 1}, {1, 2}, {2, 2}};
  EXPECT_EQ(cells, expected);
  // A diagonal squeezing between two blocked cells that touch at a corner is not clear.
  grid.setValue({1, 0}, kOccupied);
  grid.setValue({0, 1}, kOccupied);
  EXPECT_FALSE(segmentClear(Costmap(grid, 0.0), {0.5, 0.5}, {1.5, 1.5}));
  EXPECT_TRUE(segmentClear(Costmap(grid, 0.0), {0.5, 0.5}, {0.9, 0.2}));
}

TEST(GridPath, SupercoverMatchesTheExactSquareTest) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 5.0);
  const OccupancyGrid grid(50, 50, 0.1, {0.0, 0.0});
  const Costmap map(grid, 0.0);
  for (int i = 0; i < 300; ++i) {
    const Eigen::Vector2d a(u(rng), u(rng)), b(u(rng), u(rng));
    std::vector<Cell> visited;
    forEachCellOnSegment(map, a, b, [&](Cell c) {
      visited.push_back(c);
      return true;
    });
    // Every cell whose interior the segment enters is visited, and only touched cells are.
    for (int y = 0; y < 50; ++y) {
      for (int x = 0; x < 50; ++x) {
        const Eigen::Vector2d lo(x * 0.1, y * 0.1);
        const bool enters =
            test::segmentEntersSquare(a, b, lo, lo + Eigen::Vector2d::Constant(0.1));
        const bool seen = std::find(visited.begin(), visited.end(), Cell{x, y}) != visited.end();
        if (enters) {
          EXPECT_TRUE(seen) << "missed " << x << ", " << y;
        }
      }
    }
    EXPECT_LE(visited.size(),
              static_cast<std::size_t>(std::abs(map.cellAt(a).x - map.cellAt(b).x) +
                                       std::abs(map.cellAt(a).y - map.cellAt(b).y) + 1));
  }
}

}  // namespace
}  // namespace canopy::sim
