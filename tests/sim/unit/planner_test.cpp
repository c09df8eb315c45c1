#include <gtest/gtest.h>

#include <random>

#include "canopy/sim/global_planner.h"
#include "canopy/sim/grid_path.h"
#include "canopy/sim/map_loader.h"
#include "sim_test_support.h"

namespace canopy::sim {
namespace {

using test::blockedCellsOnPath;

/// A random map: scattered blocks plus diagonal "staircases" of single cells touching at their
/// corners, the layout a sampled motion check lets a path squeeze through.
OccupancyGrid randomMap(std::uint32_t seed) {
  std::mt19937 rng(seed);
  OccupancyGrid grid(80, 60, 0.05, {0.0, 0.0});
  for (int i = 0; i < 14; ++i) {
    const int x = static_cast<int>(rng() % 76), y = static_cast<int>(rng() % 56);
    const int w = 1 + static_cast<int>(rng() % 6), h = 1 + static_cast<int>(rng() % 6);
    for (int dy = 0; dy < h; ++dy)
      for (int dx = 0; dx < w; ++dx)
        grid.setValue({std::min(79, x + dx), std::min(59, y + dy)}, kOccupied);
  }
  for (int s = 0; s < 3; ++s) {
    const int x = static_cast<int>(rng() % 60), y = static_cast<int>(rng() % 40);
    for (int k = 0; k < 16; ++k) grid.setValue({x + k, y + k}, kOccupied);
  }
  return grid;
}

Eigen::Vector2d randomFree(const Costmap& map, std::mt19937& rng) {
  std::uniform_real_distribution<double> ux(0.0, map.width() * map.resolution());
  std::uniform_real_distribution<double> uy(0.0, map.height() * map.resolution());
  for (;;) {
    const Eigen::Vector2d p(ux(rng), uy(rng));
    if (!map.blockedAt(p)) return p;
  }
}

TEST(Planner, NeverReturnsAPathThroughABlockedCell) {
  int planned = 0, repaired = 0;
  for (std::uint32_t seed = 1; seed <= 40; ++seed) {
    const OccupancyGrid grid = randomMap(seed);
    const Costmap map(grid, seed % 2 == 0 ? 0.0 : 0.06);  // bare grid corners and inflated ones
    std::mt19937 rng(seed * 31);
    for (int q = 0; q < 4; ++q) {
      const Eigen::Vector2d a = randomFree(map, rng), b = randomFree(map, rng);
      PlanOptions options;
      options.seed = seed;
      options.check_resolution = 0.05;  // coarse on purpose: OMPL alone would cut corners
      options.time_limit = 0.5;
      const PlanResult result = planPath(map, a, b, options);
      repaired += result.repaired_segments;
      if (!result.ok) {
        // Only when no grid path exists at all.
        EXPECT_TRUE(gridSearch(map, a, b).empty()) << "seed " << seed << ": " << result.error;
        continue;
      }
      ++planned;
      ASSERT_GE(result.points.size(), 2u);
      EXPECT_TRUE(result.points.front().isApprox(a));
      EXPECT_TRUE(result.points.back().isApprox(b));
      const auto hits = blockedCellsOnPath(map, result.points);
      EXPECT_TRUE(hits.empty()) << "seed " << seed << " query " << q << ": " << hits.front();
    }
  }
  EXPECT_GT(planned, 100);
  // The coarse check made OMPL cut corners at least once, and the exact check caught it.
  EXPECT_GT(repaired, 0);
}

TEST(Planner, CornerSqueezeBetweenDiagonalCellsIsRefused) {
  // A wall with one diagonal "gap" where two cells touch only at a corner: no path through it.
  OccupancyGrid grid(20, 20, 0.1, {0.0, 0.0});
  for (int y = 0; y < 20; ++y) grid.setValue({10, y}, kOccupied);
  grid.setValue({10, 10}, kFree);
  grid.setValue({11, 10}, kOccupied);
  grid.setValue({10, 11}, kOccupied);
  grid.setValue({9, 11}, kFree);
  const Costmap map(grid, 0.0);
  PlanOptions options;
  options.check_resolution = 0.1;
  const PlanResult result = planPath(map, {0.5, 0.5}, {1.9, 0.5}, options);
  if (result.ok) {
    const auto hits = blockedCellsOnPath(map, result.points);
    EXPECT_TRUE(hits.empty()) << hits.front();
  }
  EXPECT_TRUE(gridSearch(map, {0.5, 0.5}, {1.9, 0.5}).empty());
  EXPECT_FALSE(result.ok);
  EXPECT_EQ(result.error, "no path");
}

TEST(Planner, DeterministicForASeed) {
  const OccupancyGrid grid = loadMap(test::sourcePath("examples/maps/warehouse.yaml"));
  const Costmap map(grid, 0.25);
  PlanOptions options;
  options.seed = 42;
  const PlanResult a = planPath(map, {1.0, 1.0}, {19.0, 13.0}, options);
  const PlanResult b = planPath(map, {1.0, 1.0}, {19.0, 13.0}, options);
  ASSERT_TRUE(a.ok) << a.error;
  ASSERT_EQ(a.points.size(), b.points.size());
  for (std::size_t i = 0; i < a.points.size(); ++i) EXPECT_EQ(a.points[i], b.points[i]);
  EXPECT_TRUE(blockedCellsOnPath(map, a.points).empty());
}

TEST(Planner, SaysWhyItFails) {
  const OccupancyGrid grid = loadMap(test::sourcePath("examples/maps/corridor.yaml"));
  Costmap map(grid, 0.25);
  EXPECT_EQ(planPath(map, {1.0, 2.0}, {5.0, 3.0}).error, "goal blocked");  // next to a wall
  EXPECT_TRUE(planPath(map, {1.0, 2.0}, {19.0, 2.0}).ok);
  Obstacle cart;
  cart.min = {9.8, 1.3};
  cart.max = {10.2, 2.7};
  map.add(cart);
  EXPECT_EQ(planPath(map, {1.0, 2.0}, {19.0, 2.0}).error, "no path");
}

TEST(Planner, LeavesAnInflatedBandItStartsIn) {
  const OccupancyGrid grid(60, 60, 0.05, {0.0, 0.0});
  Costmap map(grid, 0.2);
  Obstacle box;
  box.min = {1.0, 1.0};
  box.max = {1.5, 1.5};
  map.add(box);
  const Eigen::Vector2d start(0.9, 1.25);  // 0.1 from the box: inside the band
  ASSERT_TRUE(map.blockedAt(start));
  const PlanResult r = planPath(map, start, {0.3, 0.3});
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_TRUE(blockedCellsOnPath(map, {r.points.begin() + 1, r.points.end()}).empty());
}

}  // namespace
}  // namespace canopy::sim
