#pragma once

/// Global planning: OMPL's RRTConnect on a costmap (OMPL stays inside global_planner.cpp), then
/// the exact check of grid_path.h on every segment. Segments that fail are replaced by a grid
/// search, and the path is shortcut with the exact check, so a returned path never touches a
/// blocked cell. Deterministic for a given seed, start, goal and costmap (the sampler is seeded,
/// and RRTConnect stops at its first solution).

#include <cstdint>
#include <string>
#include <vector>

#include "canopy/sim/costmap.h"

namespace canopy::sim {

struct PlanOptions {
  std::uint32_t seed = 1;
  double time_limit = 1.0;  ///< Wall-clock seconds for OMPL.
  /// When not 0, OMPL stops after this many iterations instead (time_limit is ignored): the
  /// plan no longer depends on how fast the machine is.
  std::uint32_t max_iterations = 0;
  /// OMPL's motion-check resolution as a fraction of the space's extent (OMPL's convention).
  double check_resolution = 0.002;
};

struct PlanResult {
  bool ok = false;
  std::vector<Eigen::Vector2d> points;  ///< From start to goal, each segment clear.
  std::string error;                    ///< Why planning failed ("goal blocked", ...).
  int repaired_segments = 0;            ///< Segments OMPL returned that failed the exact check.
  double seconds = 0.0;                 ///< Wall-clock planning time.
};

PlanResult planPath(const Costmap& map, const Eigen::Vector2d& start, const Eigen::Vector2d& goal,
                    const PlanOptions& options = {});

}  // namespace canopy::sim
